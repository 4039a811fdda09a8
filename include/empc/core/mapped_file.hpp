#pragma once
// A read-only memory map of a whole file: its pages are read on first touch, so a reader that looks at
// a few parts of a large file reads only those. Move-only; unmaps on destruction.
#include <cstddef>
#include <string>
#include <string_view>

namespace empc {

class MappedFile {
public:
  MappedFile() = default;
  /// Maps `path` read-only. Throws empc::InputError naming the path when it cannot be opened or mapped.
  explicit MappedFile(const std::string& path);
  MappedFile(MappedFile&& other) noexcept;
  MappedFile& operator=(MappedFile&& other) noexcept;
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;
  ~MappedFile();

  const unsigned char* data() const { return data_; }
  std::size_t size() const { return size_; }
  std::string_view view() const { return {reinterpret_cast<const char*>(data_), size_}; }
  const std::string& path() const { return path_; }

private:
  void release() noexcept;
  std::string path_;
  const unsigned char* data_ = nullptr;
  std::size_t size_ = 0;
};

}  // namespace empc
