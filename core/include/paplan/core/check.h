// PAPLAN_DCHECK: debug-only precondition checks for kernels (STYLE "Kernels").
#pragma once

#include <cstdio>
#include <cstdlib>

#ifdef NDEBUG
#define PAPLAN_DCHECK(cond) ((void)0)
#else
#define PAPLAN_DCHECK(cond)                                                              \
  ((cond) ? (void)0                                                                      \
          : (std::fprintf(stderr, "%s:%d: PAPLAN_DCHECK failed: %s\n", __FILE__, __LINE__, \
                          #cond),                                                        \
             std::abort()))
#endif
