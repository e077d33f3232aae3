// Weights files (pose/checkpoint.h): an rbpsim checkpoint or an official .pth,
// both zip archives read by LibTorch (PyTorchStreamReader, its unpickler) and,
// for a .pth, rbpsim's state_dict pickle reader. A hostile file is an
// InputError, never a crash, hang or unbounded allocation.
//
// LoadWeights is what `--estimator rbp:PATH` and `pose-net --weights` call. It
// is given a tiny network (the seeds in corpus/checkpoint are written for it)
// and refuses a checkpoint of another network before building it, so no input
// makes this target allocate a network from widths read in the file.
// LibTorch itself is prebuilt and uninstrumented: memory errors inside it are
// seen only when they crash.
#include <torch/torch.h>

#include "core/error.h"
#include "fuzz_files.h"
#include "pose/checkpoint.h"

namespace {

rbpsim::pose::NetConfig Tiny() {
  rbpsim::pose::NetConfig c = rbpsim::pose::NetConfig::Cpu();
  c.preset = "custom";
  c.num_points = 128;  // the least the pooling levels allow with neighbor_num 10
  c.prior_points = 128;
  c.encoder = {4, 4, 8, 8, 8};
  c.head = {8, 8, 8};
  c.face_block = {8, 8, 8};
  c.face_hidden = 8;
  c.face_decoder = {8, 8};
  c.prior_hidden = {8, 8};
  c.seman_channels = 2;
  return c;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace rbpsim;
  static const pose::NetConfig config = [] {
    torch::set_num_threads(1);
    return Tiny();
  }();
  const fuzz::fs::path path =
      fuzz::WriteScratchFile(fuzz::FreshScratch(), "weights.pth", fuzz::AsView(data, size));
  try {
    pose::LoadWeights(path.string(), config);
  } catch (const InputError&) {
  }
  return 0;
}
