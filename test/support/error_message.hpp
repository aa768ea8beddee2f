// What a call throws, as one string: the tests' common way to compare a
// refusal's one-line message with EXPECT_EQ (or search it with find).
#pragma once

#include <stdexcept>
#include <string>
#include <utility>

namespace boomsense::testing {

// The message of the `Error` that `call()` throws, or `none` when it throws
// nothing; any other exception escapes and fails the test.
template <typename Error = std::runtime_error, typename Call>
std::string error_message(Call&& call, std::string none = "") {
  try {
    std::forward<Call>(call)();
  } catch (const Error& e) {
    return e.what();
  }
  return none;
}

}  // namespace boomsense::testing
