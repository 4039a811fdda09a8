#pragma once
// The message of the empc::Error a callable throws, or "no error".
#include <string>

#include "empc/core/error.hpp"

namespace empc::testing {

template <class F>
std::string error_of(const F& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace empc::testing
