// The message of the vseg::Error a callable throws, for tests of clean refusals.
#pragma once
#include <functional>
#include <string>

#include "core/error.hpp"

namespace vseg::testing {

// "<no error>" when f returns normally; anything other than vseg::Error propagates.
inline std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "<no error>";
}

}  // namespace vseg::testing
