#pragma once
// What a harness may see: bad input is a ConfigError or InputError (the program's exit 2). Anything else
// escaping the readers (another exception, a crash, a sanitizer report, a hang) is a finding.
#include "common/error.hpp"

#include <cstdio>
#include <cstdlib>
#include <exception>

namespace diaphragm::fuzz {

template <class F>
void expect_clean(F body) {
  try {
    body();
  } catch (const ConfigError&) {
  } catch (const InputError&) {
  } catch (const std::exception& e) {
    std::fprintf(stderr, "finding: an unexpected exception escaped: %s\n", e.what());
    std::abort();
  }
}

}  // namespace diaphragm::fuzz
