// How much work a test gives itself. The sanitizer build runs the in-process
// tests several times slower, and CI runs both builds on 2 cores, so the
// heaviest tests take a smaller sample there: every path still runs under
// the sanitizers, and the plain build keeps the full sizes (and the
// statistics they support).
#pragma once

namespace flotilla::testing {

#ifdef FLOTILLA_SANITIZED
inline constexpr bool kSanitized = true;
#else
inline constexpr bool kSanitized = false;
#endif

// `full` in the plain build, `sanitized` under the sanitizers.
constexpr int Sized(int full, int sanitized) { return kSanitized ? sanitized : full; }

}  // namespace flotilla::testing
