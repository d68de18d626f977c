#pragma once
// One golden-file comparison for the JSON goldens: every key of the golden is
// there (none gone, none new), arrays keep their length, numbers agree within
// frac * |golden| + abs, everything else is equal. `skip_key` names a key the
// comparison passes over (empty: none).
#include <gtest/gtest.h>

#include <cmath>
#include <string>

namespace test_common {

template <class Json>
void compare_golden(const Json& want, const Json& got, const std::string& at, double frac, double abs,
                    const std::string& skip_key = {}) {
  if (want.is_object()) {
    ASSERT_TRUE(got.is_object()) << at << " is " << got.dump();
    for (const auto& [k, v] : want.items()) {
      if (!skip_key.empty() && k == skip_key) continue;
      ASSERT_TRUE(got.contains(k)) << at << "." << k << " is gone";
      compare_golden(v, got.at(k), at + "." + k, frac, abs, skip_key);
    }
    for (const auto& [k, v] : got.items()) EXPECT_TRUE(want.contains(k)) << at << "." << k << " is new";
  } else if (want.is_array()) {
    ASSERT_TRUE(got.is_array() && got.size() == want.size()) << at;
    for (size_t i = 0; i < want.size(); ++i) {
      compare_golden(want[i], got[i], at + "[" + std::to_string(i) + "]", frac, abs, skip_key);
    }
  } else if (want.is_null()) {
    EXPECT_TRUE(got.is_null()) << at << " was null, is " << got.dump();
  } else if (want.is_number()) {
    ASSERT_TRUE(got.is_number()) << at << " was " << want.dump() << ", is " << got.dump();
    const double w = want.template get<double>(), g = got.template get<double>();
    EXPECT_NEAR(g, w, frac * std::fabs(w) + abs) << at;
  } else {
    EXPECT_EQ(got, want) << at;
  }
}

}  // namespace test_common
