#pragma once
// Builds pickles opcode by opcode, for tests of the state_dict reader with
// hostile inputs (cycles, deep nesting, bad tensor records). Protocol 2 opcodes.

#include <cstdint>
#include <string>
#include <vector>

namespace rbpsim::pose::testing {

struct PickleBytes {
  std::string bytes;

  PickleBytes& Proto() { return Raw("\x80\x02"); }
  PickleBytes& Stop() { return Raw("."); }
  PickleBytes& EmptyDict() { return Raw("}"); }
  PickleBytes& SetItem() { return Raw("s"); }
  PickleBytes& Str(const std::string& s) {  // BINUNICODE
    Raw("X");
    Le(s.size(), 4);
    return Raw(s);
  }
  PickleBytes& Int(int64_t v) {  // LONG1 with 8 bytes
    Raw("\x8a");
    bytes += '\x08';
    Le(static_cast<uint64_t>(v), 8);
    return *this;
  }
  PickleBytes& Put(uint32_t memo) {  // LONG_BINPUT
    Raw("r");
    Le(memo, 4);
    return *this;
  }
  PickleBytes& Get(uint32_t memo) {  // LONG_BINGET
    Raw("j");
    Le(memo, 4);
    return *this;
  }
  PickleBytes& Ints(const std::vector<int64_t>& v) {
    Raw("(");
    for (int64_t x : v) Int(x);
    return Raw("t");
  }
  /// torch._utils._rebuild_tensor_v2(FloatStorage `key` of `storage_numel`
  /// floats, offset, sizes, strides, False).
  PickleBytes& Tensor(const std::string& key, int64_t offset, const std::vector<int64_t>& sizes,
                      const std::vector<int64_t>& strides, int64_t storage_numel = 1 << 20) {
    PickleBytes args;
    args.Int(offset).Ints(sizes).Ints(strides);
    return TensorArgs(key, args.bytes, storage_numel);
  }
  /// The same with the offset, size and stride arguments given as raw opcodes.
  PickleBytes& TensorRaw(const std::string& key, const std::string& offset,
                         const std::string& sizes, const std::string& strides) {
    return TensorArgs(key, offset + sizes + strides);
  }

 private:
  PickleBytes& Raw(const std::string& s) {
    bytes += s;
    return *this;
  }
  void Le(uint64_t v, int n) {
    for (int k = 0; k < n; ++k) bytes += static_cast<char>((v >> (8 * k)) & 0xff);
  }
  PickleBytes& TensorArgs(const std::string& key, const std::string& rest,
                          int64_t storage_numel = 1 << 20) {
    Raw("ctorch._utils\n_rebuild_tensor_v2\n(");
    Raw("(").Str("storage").Raw("ctorch\nFloatStorage\n").Str(key).Str("cpu").Int(storage_numel);
    Raw("tQ").Raw(rest).Raw("\x89tR");
    return *this;
  }
};

}  // namespace rbpsim::pose::testing
