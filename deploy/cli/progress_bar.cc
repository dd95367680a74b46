#include "deploy/cli/progress_bar.h"

#include <unistd.h>

namespace flotilla::deploy {

ProgressBar::ProgressBar(FILE* out, std::string what)
    : out_(out), tty_(isatty(fileno(out)) == 1), what_(std::move(what)), start_(std::chrono::steady_clock::now()) {}

ProgressBar::~ProgressBar() {
  if (drawn_) std::fputc('\n', out_);
}

void ProgressBar::Update(int done, int total) {
  if (!tty_ || total <= 0) return;
  constexpr int kWidth = 30;
  const int filled = kWidth * done / total;
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  char eta[32] = "ETA --";
  if (done > 0 && done < total) {
    std::snprintf(eta, sizeof eta, "ETA %.0f s", elapsed * (total - done) / done);
  } else if (done == total) {
    std::snprintf(eta, sizeof eta, "%.1f s", elapsed);
  }
  std::string bar(static_cast<size_t>(filled), '=');
  bar.resize(kWidth, ' ');
  std::fprintf(out_, "\r%s [%s] %d/%d runs  %s   ", what_.c_str(), bar.c_str(), done, total, eta);
  std::fflush(out_);
  drawn_ = true;
}

}  // namespace flotilla::deploy
