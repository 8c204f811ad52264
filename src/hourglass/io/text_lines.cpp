#include "hourglass/io/text_lines.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <utility>

#include <zlib.h>

namespace hourglass::io_detail {

namespace {

constexpr std::size_t kChunk = 1 << 18;

gzFile as_gz(void* p) { return static_cast<gzFile>(p); }

// The compression a file's first bytes announce, or nullptr for none that we know.
const char* other_compression(const unsigned char* b, std::size_t n) {
  auto starts = [&](std::initializer_list<unsigned char> magic) {
    if (n < magic.size()) return false;
    std::size_t k = 0;
    for (unsigned char m : magic)
      if (b[k++] != m) return false;
    return true;
  };
  if (starts({'B', 'Z', 'h'})) return "bzip2";
  if (starts({0xFD, '7', 'z', 'X', 'Z', 0x00})) return "xz";
  if (starts({0x28, 0xB5, 0x2F, 0xFD})) return "zstd";
  if (starts({'P', 'K', 0x03, 0x04})) return "zip";
  return nullptr;
}

}  // namespace

LineReader::LineReader(std::string path) : path_(std::move(path)) {
  unsigned char magic[6] = {};
  std::size_t n = 0;
  {
    std::FILE* f = std::fopen(path_.c_str(), "rb");
    if (f == nullptr) throw IoError(fmt::format("{}: cannot open for reading ({})", path_, std::strerror(errno)));
    n = std::fread(magic, 1, sizeof magic, f);
    std::fclose(f);
  }
  if (const char* kind = other_compression(magic, n))
    throw IoError(fmt::format("{}: the file is {}-compressed; only plain text and gzip (.gz) are read: "
                              "decompress it first",
                              path_, kind));
  compressed_ = n >= 2 && magic[0] == 0x1f && magic[1] == 0x8b;
  gz_ = gzopen(path_.c_str(), "rb");
  if (gz_ == nullptr) throw IoError(fmt::format("{}: cannot open for reading", path_));
  gzbuffer(as_gz(gz_), kChunk);
  buffer_.resize(kChunk);
}

LineReader::~LineReader() {
  if (gz_ != nullptr) gzclose(as_gz(gz_));
}

LineReader::LineReader(LineReader&& o) noexcept
    : path_(std::move(o.path_)),
      gz_(std::exchange(o.gz_, nullptr)),
      compressed_(o.compressed_),
      buffer_(std::move(o.buffer_)),
      begin_(o.begin_),
      end_(o.end_),
      line_(o.line_) {}

bool LineReader::refill() {
  if (begin_ > 0) {
    std::memmove(buffer_.data(), buffer_.data() + begin_, end_ - begin_);
    end_ -= begin_;
    begin_ = 0;
  }
  if (end_ == buffer_.size()) buffer_.resize(2 * buffer_.size());  // a line longer than the buffer
  const auto want = static_cast<unsigned>(buffer_.size() - end_);
  const int got = gzread(as_gz(gz_), buffer_.data() + end_, want);
  int code = Z_OK;
  const char* message = gzerror(as_gz(gz_), &code);
  if (got < 0 || (code != Z_OK && code != Z_STREAM_END)) {
    if (compressed_)
      throw IoError(fmt::format("{}: gzip-compressed data is corrupt or truncated after line {} (zlib: {})", path_,
                                line_, message));
    throw IoError(fmt::format("{}: read error after line {} ({})", path_, line_, message));
  }
  end_ += static_cast<std::size_t>(got);
  return got > 0;
}

bool LineReader::next(std::string& line) {
  std::size_t scanned = begin_;
  while (true) {
    const void* nl = std::memchr(buffer_.data() + scanned, '\n', end_ - scanned);
    if (nl != nullptr) {
      const auto stop = static_cast<std::size_t>(static_cast<const char*>(nl) - buffer_.data());
      line.assign(buffer_.data() + begin_, stop - begin_);
      begin_ = stop + 1;
      break;
    }
    const std::size_t pending = end_ - begin_;
    if (!refill()) {
      if (end_ == begin_) return false;
      line.assign(buffer_.data() + begin_, end_ - begin_);  // a last line without '\n'
      begin_ = end_;
      break;
    }
    scanned = begin_ + pending;
  }
  ++line_;
  if (!line.empty() && line.back() == '\r') line.pop_back();
  return true;
}

}  // namespace hourglass::io_detail
