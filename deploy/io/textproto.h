// Loading human-written Protobuf text-format files (.textproto): unknown
// fields are rejected, and every error names the file, line and column.
#pragma once

#include <google/protobuf/message.h>
#include <google/protobuf/text_format.h>

#include <memory>
#include <string>

#include "synth/status.h"

namespace flotilla::deploy {

// Where the fields of a parsed message were written, as "file:line:col".
class SourceMap {
 public:
  SourceMap(std::string path, const google::protobuf::TextFormat::ParseInfoTree* tree,
            const google::protobuf::Descriptor* descriptor)
      : path_(std::move(path)), tree_(tree), descriptor_(descriptor) {}

  // The location of element `index` of field `name` (index -1: a singular
  // field), or of the file itself when the field was not written.
  std::string At(const std::string& name, int index = -1) const;
  // The map of a nested message field.
  SourceMap Nested(const std::string& name, int index = -1) const;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  const google::protobuf::TextFormat::ParseInfoTree* tree_;  // may be null
  const google::protobuf::Descriptor* descriptor_;
};

// A parsed file: the message and where its fields were written. Movable.
template <typename Msg>
struct Parsed {
  Msg message;
  std::unique_ptr<google::protobuf::TextFormat::ParseInfoTree> tree;
  std::string path;
  SourceMap map() const { return SourceMap(path, tree.get(), Msg::descriptor()); }
};

// Parses `text` (read from `path`, named in errors) into `msg`.
Status ParseTextproto(const std::string& path, const std::string& text, google::protobuf::Message* msg,
                      google::protobuf::TextFormat::ParseInfoTree* tree);

// What ReadFile takes at most (a history of many long runs stays far below).
inline constexpr uint64_t kMaxFileBytes = uint64_t{1} << 30;

// Reads a whole regular file; NotFound if it cannot be opened.
StatusOr<std::string> ReadFile(const std::string& path);

template <typename Msg>
StatusOr<Parsed<Msg>> LoadTextproto(const std::string& path) {
  auto text = ReadFile(path);
  if (!text.ok()) return text.status();
  Parsed<Msg> p;
  p.path = path;
  p.tree = std::make_unique<google::protobuf::TextFormat::ParseInfoTree>();
  if (Status s = ParseTextproto(path, *text, &p.message, p.tree.get()); !s.ok()) return s;
  return p;
}

}  // namespace flotilla::deploy
