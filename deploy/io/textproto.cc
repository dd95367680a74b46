#include "deploy/io/textproto.h"

#include <google/protobuf/io/tokenizer.h>

#include <filesystem>
#include <fstream>
#include <sstream>

namespace flotilla::deploy {

namespace {

// Keeps the first error with its position (protobuf counts from 0).
class FirstError : public google::protobuf::io::ErrorCollector {
 public:
  void AddError(int line, google::protobuf::io::ColumnNumber column, const std::string& message) override {
    if (!has_error_) {
      has_error_ = true;
      line_ = line;
      column_ = column;
      message_ = message;
    }
  }
  void AddWarning(int, google::protobuf::io::ColumnNumber, const std::string&) override {}
  bool has_error() const { return has_error_; }
  std::string Format(const std::string& path) const {
    return path + ":" + std::to_string(line_ + 1) + ":" + std::to_string(column_ + 1) + ": " + message_;
  }

 private:
  bool has_error_ = false;
  int line_ = 0;
  int column_ = 0;
  std::string message_;
};

}  // namespace

std::string SourceMap::At(const std::string& name, int index) const {
  if (tree_ && descriptor_) {
    if (const auto* field = descriptor_->FindFieldByName(name)) {
      const auto loc = tree_->GetLocation(field, index);
      if (loc.line >= 0) return path_ + ":" + std::to_string(loc.line + 1) + ":" + std::to_string(loc.column + 1);
    }
  }
  return path_;
}

SourceMap SourceMap::Nested(const std::string& name, int index) const {
  if (tree_ && descriptor_) {
    if (const auto* field = descriptor_->FindFieldByName(name); field && field->message_type()) {
      return SourceMap(path_, tree_->GetTreeForNested(field, index), field->message_type());
    }
  }
  return SourceMap(path_, nullptr, nullptr);
}

Status ParseTextproto(const std::string& path, const std::string& text, google::protobuf::Message* msg,
                      google::protobuf::TextFormat::ParseInfoTree* tree) {
  google::protobuf::TextFormat::Parser parser;
  FirstError errors;
  parser.RecordErrorsTo(&errors);
  parser.WriteLocationsTo(tree);
  // Unknown fields and extensions stay errors (the parser's default).
  if (!parser.ParseFromString(text, msg) || errors.has_error()) {
    return Status::InvalidArgument(errors.has_error() ? errors.Format(path) : path + ": could not be parsed");
  }
  return Status::Ok();
}

StatusOr<std::string> ReadFile(const std::string& path) {
  // Only regular files: a path to /dev/zero or a FIFO would never end (or
  // never open), and a folder reads as empty.
  std::error_code ec;
  const auto st = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(st)) return Status::NotFound(path + ": cannot open the file");
  if (!std::filesystem::is_regular_file(st)) return Status::InvalidArgument(path + ": not a regular file");
  if (std::filesystem::file_size(path, ec) > kMaxFileBytes) {
    return Status::InvalidArgument(path + ": larger than " + std::to_string(kMaxFileBytes >> 20) + " MiB");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::NotFound(path + ": cannot open the file");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) return Status::DataLoss(path + ": read error");
  return ss.str();
}

}  // namespace flotilla::deploy
