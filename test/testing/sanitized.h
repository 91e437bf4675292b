// Whether this test binary runs under the sanitizers (PAPLAN_SANITIZE, test/CMakeLists.txt), and
// the case counts that depend on it. AddressSanitizer and UndefinedBehaviorSanitizer slow the
// float64 perception reference (Eigen's fixed-size products) 15 to 50 times, so the few tests
// that repeat it over many seeded frames run fewer of them there; every code path they cover
// still runs, with the same assertions, and the plain build runs them all (docs/decisions.md,
// "What CI runs").
#pragma once

namespace paplan::testing {

#if defined(PAPLAN_TEST_SANITIZED) || defined(__SANITIZE_ADDRESS__)
inline constexpr bool kSanitized = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(undefined_behavior_sanitizer)
inline constexpr bool kSanitized = true;
#else
inline constexpr bool kSanitized = false;
#endif
#else
inline constexpr bool kSanitized = false;
#endif

// `plain` in a plain build, `sanitized` in a sanitized one.
constexpr int CasesUnlessSanitized(int plain, int sanitized) { return kSanitized ? sanitized : plain; }

}  // namespace paplan::testing
