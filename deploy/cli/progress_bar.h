// A one-line progress bar with an ETA on a terminal; silent otherwise.
#pragma once

#include <chrono>
#include <cstdio>
#include <string>

namespace flotilla::deploy {

class ProgressBar {
 public:
  // Draws on `out` only if it is a terminal.
  ProgressBar(FILE* out, std::string what);
  ~ProgressBar();  // ends the line
  void Update(int done, int total);

 private:
  FILE* out_;
  bool tty_;
  std::string what_;
  std::chrono::steady_clock::time_point start_;
  bool drawn_ = false;
};

}  // namespace flotilla::deploy
