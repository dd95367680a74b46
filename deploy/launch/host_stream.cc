#include "deploy/launch/host_stream.h"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <sstream>

namespace flotilla::deploy {

namespace {

constexpr char kMagic[] = "flotilla-host 1 ";
constexpr size_t kMaxLine = 4096;

bool PlainPart(const std::string& s) {
  if (s.empty() || s == "." || s == ".." || s.front() == '-') return false;
  return std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isalnum(c) || c == '.' || c == '_' || c == '-'; });
}

template <typename T>
bool ParseNumber(const std::string& s, T& v) {
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  return ec == std::errc() && end == s.data() + s.size() && !s.empty();
}

// Reads exactly n bytes, or says why not.
Status ReadExactly(int fd, char* buf, size_t n, const std::string& what) {
  size_t got = 0;
  while (got < n) {
    const ssize_t r = read(fd, buf + got, n - got);
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) return Status::Unavailable("reading " + what + ": " + std::strerror(errno));
    if (r == 0) return Status::InvalidArgument(what + " ended after " + std::to_string(got) + " of " + std::to_string(n) + " bytes");
    got += static_cast<size_t>(r);
  }
  return Status::Ok();
}

}  // namespace

bool SafeRelativePath(const std::string& path) {
  if (path.empty() || path.size() > 255) return false;
  size_t start = 0;
  for (;;) {
    const size_t slash = path.find('/', start);
    if (!PlainPart(path.substr(start, slash == std::string::npos ? std::string::npos : slash - start))) return false;
    if (slash == std::string::npos) return true;
    start = slash + 1;
  }
}

std::string LaunchFrame(const pb::HostLaunch& launch) {
  const std::string bytes = launch.SerializeAsString();
  return kMagic + std::to_string(bytes.size()) + "\n" + bytes;
}

StatusOr<pb::HostLaunch> ReadLaunch(int fd) {
  // The header, a byte at a time: nothing after it may be consumed.
  std::string header;
  for (;;) {
    char c = 0;
    if (Status st = ReadExactly(fd, &c, 1, "the launch's header"); !st.ok()) return st;
    if (c == '\n') break;
    header += c;
    if (header.size() > 64) break;
  }
  const size_t magic = sizeof kMagic - 1;
  size_t length = 0;
  if (header.compare(0, magic, kMagic) != 0 || !ParseNumber(header.substr(std::min(magic, header.size())), length)) {
    return Status::InvalidArgument("standard input does not start with \"flotilla-host 1 LENGTH\": this command is "
                                   "started by flotilla run --hosts, over ssh");
  }
  if (length > kMaxLaunchBytes) {
    return Status::InvalidArgument("a launch of " + std::to_string(length) + " bytes is more than the " +
                                   std::to_string(kMaxLaunchBytes) + " allowed");
  }
  std::string bytes(length, '\0');
  if (Status st = ReadExactly(fd, bytes.data(), length, "the launch"); !st.ok()) return st;
  pb::HostLaunch launch;
  if (!launch.ParseFromString(bytes)) return Status::InvalidArgument("the launch is not a HostLaunch message");
  return launch;
}

std::string StartedLine(const std::string& name, int pid) { return "started " + name + " " + std::to_string(pid) + "\n"; }

std::string EndedLine(const std::string& name, int exit_code, int signal) {
  return "ended " + name + " " + std::to_string(exit_code) + " " + std::to_string(signal) + "\n";
}

std::string FrameHeader(const char* word, const std::string& name, size_t length) {
  return std::string(word) + " " + name + " " + std::to_string(length) + "\n";
}

namespace {

std::string Frame(const char* word, const std::string& name, std::string_view content) {
  std::string f = FrameHeader(word, name, content.size());
  f.append(content);
  return f;
}

}  // namespace

std::string FileFrame(const std::string& name, std::string_view content) { return Frame("file", name, content); }
std::string PartFrame(const std::string& name, std::string_view content) { return Frame("part", name, content); }

Status SendFileFrames(const std::string& path, const std::string& name, uint64_t max_bytes, size_t part_bytes,
                      const std::function<bool(std::string_view)>& say) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return Status::NotFound(path + ": cannot read (" + std::strerror(errno) + ")");
  part_bytes = std::max<size_t>(part_bytes, 1);
  std::string piece(part_bytes, '\0'), next(part_bytes, '\0');
  uint64_t left = max_bytes;
  auto read_piece = [&](std::string& buf) {
    const size_t want = static_cast<size_t>(std::min<uint64_t>(left, part_bytes));
    buf.resize(part_bytes);
    const size_t got = want ? std::fread(buf.data(), 1, want, f) : 0;
    buf.resize(got);
    left -= got;
    return got == want && left > 0;  // more may follow
  };
  auto send = [&](const char* word, const std::string& bytes) {
    return say(FrameHeader(word, name, bytes.size())) && say(bytes);
  };
  // One piece ahead: the last piece of the file is the "file" frame.
  bool more = read_piece(piece);
  bool gone = false;
  while (more) {
    more = read_piece(next);
    if (next.empty()) break;  // the file ended on the piece's edge
    if (!send("part", piece)) {
      gone = true;
      break;
    }
    std::swap(piece, next);
  }
  const bool failed = std::ferror(f) != 0;
  std::fclose(f);
  if (gone) return Status::Unavailable("the launcher is gone");
  if (failed) return Status::DataLoss(path + ": read failed");
  if (!send("file", piece)) return Status::Unavailable("the launcher is gone");
  return Status::Ok();
}

Status HostStreamReader::Line(const std::string& line, std::vector<HostEvent>& out) {
  std::istringstream in(line);
  std::string word, name, a, b, extra;
  in >> word >> name >> a >> b >> extra;
  auto bad = [&](const std::string& why) {
    return Status::InvalidArgument("host " + host_ + " said \"" + line.substr(0, 80) + "\": " + why);
  };
  if (!parts_of_.empty() && word != "part" && word != "file") {
    return bad("a line before the last piece of " + parts_of_);
  }
  if (word == "done") {
    if (!name.empty()) return bad("done takes nothing");
    HostEvent done;
    done.kind = HostEvent::Kind::kDone;
    out.push_back(std::move(done));
    return Status::Ok();
  }
  if (!SafeRelativePath(name) || name.find('/') != std::string::npos) return bad("not a plain file or process name");
  HostEvent e;
  e.name = name;
  if (word == "started") {
    if (!ParseNumber(a, e.pid) || e.pid <= 0 || !b.empty()) return bad("started takes a name and a pid");
    e.kind = HostEvent::Kind::kStarted;
  } else if (word == "ended") {
    if (!ParseNumber(a, e.exit_code) || !ParseNumber(b, e.signal) || e.exit_code < -1 || e.exit_code > 255 ||
        e.signal < 0 || e.signal > 64 || !extra.empty()) {
      return bad("ended takes a name, an exit code and a signal");
    }
    e.kind = HostEvent::Kind::kEnded;
  } else if (word == "file" || word == "part") {
    size_t n = 0;
    if (!ParseNumber(a, n) || !b.empty()) return bad(word + " takes a name and a length");
    if (n > kMaxHostFrameBytes) return bad("a frame longer than " + std::to_string(kMaxHostFrameBytes) + " bytes");
    if (!parts_of_.empty() && name != parts_of_) return bad("another file before the last piece of " + parts_of_);
    parts_bytes_ += n;
    if (parts_bytes_ > max_file_bytes_) return bad("a file longer than " + std::to_string(max_file_bytes_) + " bytes");
    const bool last = word == "file";
    // A file's last piece streams as its parts did; a small file comes whole.
    streaming_ = !last || n > kWholeFileBytes || !parts_of_.empty();
    if (last) {
      parts_of_.clear();
      parts_bytes_ = 0;
    } else {
      parts_of_ = name;
    }
    e.kind = last ? HostEvent::Kind::kFile : HostEvent::Kind::kPart;
    if (n == 0) {
      out.push_back(std::move(e));
    } else {
      file_ = std::move(e);
      file_.content.clear();
      if (!streaming_) file_.content.reserve(n);
      file_left_ = n;
    }
    return Status::Ok();
  } else {
    return bad("not a word of the session");
  }
  out.push_back(std::move(e));
  return Status::Ok();
}

StatusOr<std::vector<HostEvent>> HostStreamReader::Feed(const char* data, size_t n) {
  if (broken_) return Status::InvalidArgument("host " + host_ + ": the session broke earlier");
  std::vector<HostEvent> out;
  size_t i = 0;
  while (i < n) {
    if (file_left_ > 0) {
      const size_t take = std::min(file_left_, n - i);
      file_.content.append(data + i, take);
      file_left_ -= take;
      i += take;
      if (file_left_ == 0) {
        out.push_back(std::move(file_));
      } else if (streaming_) {
        // What came of a large frame goes out now: a frame is never held whole.
        HostEvent piece{HostEvent::Kind::kPart, file_.name, 0, -1, 0, std::move(file_.content)};
        out.push_back(std::move(piece));
        file_.content.clear();
      }
      continue;
    }
    const char* nl = static_cast<const char*>(std::memchr(data + i, '\n', n - i));
    const size_t end = nl ? static_cast<size_t>(nl - data) : n;
    pending_.append(data + i, end - i);
    i = nl ? end + 1 : n;
    if (pending_.size() > kMaxLine) {
      broken_ = true;
      return Status::InvalidArgument("host " + host_ + " said a line longer than " + std::to_string(kMaxLine) + " bytes");
    }
    if (!nl) break;
    const std::string line = std::move(pending_);
    pending_.clear();
    if (Status st = Line(line, out); !st.ok()) {
      broken_ = true;
      return st;
    }
  }
  return out;
}

}  // namespace flotilla::deploy
