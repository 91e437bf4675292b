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

// Whether it runs under user-mode emulation (a cross build, PAPLAN_TEST_EMULATED from
// test/CMakeLists.txt): qemu runs the float kernels 20 to 50 times slower than the CPU would.
#ifdef PAPLAN_TEST_EMULATED
inline constexpr bool kEmulated = true;
#else
inline constexpr bool kEmulated = false;
#endif

// Either: the code runs several times to tens of times slower than the plain build's.
inline constexpr bool kSlowBuild = kSanitized || kEmulated;

// The factor on the budgets of the few tests that need a search to get somewhere within real
// time (budget mode through the CLI): the emulator is that much slower than the CPU.
inline constexpr int kWallClockScale = kEmulated ? 20 : 1;

// `plain` in a plain build, `sanitized` in a sanitized or an emulated one.
constexpr int CasesUnlessSanitized(int plain, int sanitized) { return kSlowBuild ? sanitized : plain; }

}  // namespace paplan::testing
