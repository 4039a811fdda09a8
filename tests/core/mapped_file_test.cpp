// MappedFile: the bytes of the file, and clear errors naming the path.
#include "empc/core/mapped_file.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <utility>

#include "empc/core/error.hpp"

namespace empc {
namespace {

namespace fs = std::filesystem;

std::string temp_path(const std::string& name) {
  return (fs::temp_directory_path() / ("empc_mapped_" + std::to_string(::getpid()) + "_" + name)).string();
}

TEST(MappedFile, HoldsTheFilesBytes) {
  const std::string path = temp_path("a.bin");
  std::string bytes(100000, '\0');
  for (std::size_t i = 0; i < bytes.size(); ++i) bytes[i] = static_cast<char>(i * 7);
  std::ofstream(path, std::ios::binary) << bytes;
  MappedFile map(path);
  EXPECT_EQ(map.size(), bytes.size());
  EXPECT_EQ(map.view(), bytes);
  MappedFile moved = std::move(map);
  EXPECT_EQ(moved.view(), bytes);
  EXPECT_EQ(map.size(), 0u);  // NOLINT(bugprone-use-after-move): the moved-from map is empty
  fs::remove(path);
  // An empty file maps to no bytes.
  const std::string empty = temp_path("empty.bin");
  std::ofstream(empty, std::ios::binary).flush();
  EXPECT_EQ(MappedFile(empty).size(), 0u);
  fs::remove(empty);
}

TEST(MappedFile, ErrorsNameThePath) {
  const std::string missing = temp_path("missing.bin");
  try {
    MappedFile map(missing);
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), missing);
    EXPECT_NE(std::string(e.what()).find("cannot read"), std::string::npos) << e.what();
  }
  const std::string folder = temp_path("folder");
  fs::create_directory(folder);
  try {
    MappedFile map(folder);
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("is a folder"), std::string::npos) << e.what();
  }
  fs::remove(folder);
}

}  // namespace
}  // namespace empc
