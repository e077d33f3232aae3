// Process-wide heap policy.
#pragma once

namespace rbpsim {

// Keeps memory that the program frees in the heap for the next allocation
// instead of handing it back to the kernel (glibc: allocations up to 32 MB
// from the heap, trimmed only above 1 GB free, 256 MB top pad; elsewhere a
// no-op). A training step frees and reallocates hundreds of MB of tensors:
// with glibc's defaults each step mapped them afresh, and the page faults took
// 43 % of its time on this project's VMs (stage-1 step at batch 32, `rbpsim
// --threads 2 bench --only train` beside a running training job: 8.2 s ->
// 2.5 s). Call once, first thing in main().
void RetainFreedHeapMemory();

}  // namespace rbpsim
