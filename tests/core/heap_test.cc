// RetainFreedHeapMemory: large blocks freed and allocated again are served
// from the heap, without new page faults (glibc only).
#include "core/heap.h"

#include <gtest/gtest.h>
#include <sys/resource.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>

#if defined(__has_feature)
#define RBPSIM_HAS_FEATURE(x) __has_feature(x)
#else
#define RBPSIM_HAS_FEATURE(x) 0
#endif

namespace rbpsim {
namespace {

long MinorFaults() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_minflt;
}

// Page faults of `rounds` rounds of: allocate kBlocks blocks of kBlockBytes,
// touch them, free them all (as a training step does with its tensors).
// Unused under ASan, where the test is skipped.
constexpr int kBlocks = 8;
constexpr size_t kBlockBytes = 4u << 20;
[[maybe_unused]] constexpr long kPagesPerRound = static_cast<long>(kBlocks * kBlockBytes / 4096);

[[maybe_unused]] long FaultsOfRounds(int rounds) {
  const long before = MinorFaults();
  for (int r = 0; r < rounds; ++r) {
    char* blocks[kBlocks];
    for (char*& b : blocks) {
      b = static_cast<char*>(std::malloc(kBlockBytes));
      if (b == nullptr) std::abort();
      std::memset(b, r, kBlockBytes);
    }
    for (char* b : blocks) std::free(b);
  }
  return MinorFaults() - before;
}

TEST(Heap, FreedBlocksAreReusedWithoutNewPageFaults) {
#if defined(__SANITIZE_ADDRESS__) || RBPSIM_HAS_FEATURE(address_sanitizer)
  // ASan replaces malloc (its own allocator, freed blocks held in quarantine),
  // so glibc's mallopt policy is not what runs.
  GTEST_SKIP() << "glibc's malloc policy, not ASan's allocator";
#elif !defined(__GLIBC__)
  GTEST_SKIP() << "the policy is glibc's mallopt";
#else
  constexpr int kRounds = 6;
  // With glibc's defaults the freed blocks go back to the kernel (unmapped or
  // trimmed off the heap), so every round faults all its pages in again.
  FaultsOfRounds(1);
  const long default_faults = FaultsOfRounds(kRounds);
  RetainFreedHeapMemory();
  FaultsOfRounds(1);  // grows the heap once
  const long retained_faults = FaultsOfRounds(kRounds);
  std::printf("minor faults per round: default %ld, retained %ld (%ld pages)\n",
              default_faults / kRounds, retained_faults / kRounds, kPagesPerRound);
  EXPECT_GT(default_faults, kRounds * kPagesPerRound / 2);
  EXPECT_LT(retained_faults, kPagesPerRound / 8);
#endif
}

}  // namespace
}  // namespace rbpsim
