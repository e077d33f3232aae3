#include "pose/pickle_reader.h"

#include <cstring>
#include <deque>
#include <map>
#include <set>

#include "core/error.h"

namespace rbpsim::pose {
namespace {

// Limits far above any state_dict (an official checkpoint has ~10^3 tensors, ~10^4
// values and 2 levels of dicts) that keep a hostile pickle from exhausting memory.
constexpr size_t kMaxValues = size_t{1} << 20;
constexpr int kMaxDictDepth = 16;
constexpr size_t kMaxNameLength = 4096;
constexpr size_t kMaxTensorDims = 64;

struct Value;
// Values live in the parser's arena: a pickle can build cycles (a dict holding
// itself) and deep nesting, which reference counting would leak or free recursively.
using ValuePtr = Value*;

// A pickled object, reduced to what a state_dict needs.
struct Value {
  enum Kind {
    kNone,
    kMark,
    kInt,
    kFloat,
    kString,
    kTuple,
    kList,
    kDict,
    kGlobal,
    kStorage,
    kTensor,
    kOpaque
  };
  Kind kind = kNone;
  int64_t i = 0;
  double f = 0;
  std::string s;                                    // string, global name, storage type
  std::vector<ValuePtr> items;                      // tuple / list
  std::vector<std::pair<ValuePtr, ValuePtr>> dict;  // dict entries in order
  PickledTensor tensor;
  std::string storage_key;
};

class Parser {
 public:
  Parser(std::string_view bytes, const std::string& where) : b_(bytes), where_(where) {}

  ValuePtr Run() {
    while (true) {
      const uint8_t op = U8();
      switch (op) {
        case 0x80:
          U8();
          break;  // PROTO
        case 0x95:
          Take(8);
          break;  // FRAME
        case '.':
          return Pop();  // STOP
        case '(':
          stack_.push_back(Make(Value::kMark));
          break;
        case 'N':
          stack_.push_back(Make(Value::kNone));
          break;
        case 0x88:
        case 0x89: {  // NEWTRUE / NEWFALSE
          auto v = Make(Value::kInt);
          v->i = op == 0x88;
          stack_.push_back(v);
          break;
        }
        case 'K':
          PushInt(U8());
          break;
        case 'M':
          PushInt(LE(2));
          break;
        case 'J':
          PushInt(static_cast<int32_t>(LE(4)));
          break;
        case 0x8a: {  // LONG1
          const int n = U8();
          if (n > 8) Fail(fmt::format("LONG1 of {} bytes does not fit 64 bits", n));
          std::string_view d = Take(n);
          int64_t v = 0;
          for (int k = n - 1; k >= 0; --k) v = (v << 8) | static_cast<uint8_t>(d[k]);
          if (n > 0 && n < 8 && (static_cast<uint8_t>(d[n - 1]) & 0x80)) v -= int64_t{1} << (8 * n);
          PushInt(v);
          break;
        }
        case 'G': {  // BINFLOAT, big-endian double
          std::string_view d = Take(8);
          uint64_t bits = 0;
          for (int k = 0; k < 8; ++k) bits = (bits << 8) | static_cast<uint8_t>(d[k]);
          auto v = Make(Value::kFloat);
          std::memcpy(&v->f, &bits, 8);
          stack_.push_back(v);
          break;
        }
        case 'X':
          PushString(Take(LE(4)));
          break;  // BINUNICODE
        case 0x8c:
          PushString(Take(U8()));
          break;  // SHORT_BINUNICODE
        case 0x8d:
          PushString(Take(LE(8)));
          break;  // BINUNICODE8
        case 'T':
          PushString(Take(LE(4)));
          break;  // BINSTRING
        case 'U':
          PushString(Take(U8()));
          break;  // SHORT_BINSTRING
        case 'C':
          PushString(Take(U8()));
          break;  // SHORT_BINBYTES
        case 'B':
          PushString(Take(LE(4)));
          break;     // BINBYTES
        case 'c': {  // GLOBAL "module\nname\n"
          const std::string module = Line();
          const std::string name = Line();
          PushGlobal(module, name);
          break;
        }
        case 0x93: {  // STACK_GLOBAL
          auto name = Pop(), module = Pop();
          PushGlobal(module->s, name->s);
          break;
        }
        case 'q':
          Put(U8());
          break;
        case 'r':
          Put(LE(4));
          break;
        case 0x94:
          memo_[static_cast<int64_t>(memo_.size())] = Top();
          break;  // MEMOIZE
        case 'h':
          stack_.push_back(Memo(U8()));
          break;
        case 'j':
          stack_.push_back(Memo(LE(4)));
          break;
        case ')':
          stack_.push_back(Make(Value::kTuple));
          break;
        case 't': {
          auto v = Make(Value::kTuple);
          v->items = PopToMark();
          stack_.push_back(v);
          break;
        }
        case 0x85:
        case 0x86:
        case 0x87: {  // TUPLE1..3
          auto v = Make(Value::kTuple);
          const int n = op - 0x84;
          if (static_cast<int>(stack_.size()) < n) Fail("stack underflow");
          v->items.assign(stack_.end() - n, stack_.end());
          stack_.resize(stack_.size() - n);
          stack_.push_back(v);
          break;
        }
        case ']':
          stack_.push_back(Make(Value::kList));
          break;
        case 'a': {
          auto item = Pop();
          Top()->items.push_back(item);
          break;
        }
        case 'e': {
          auto items = PopToMark();
          auto list = Top();
          list->items.insert(list->items.end(), items.begin(), items.end());
          break;
        }
        case '}':
          stack_.push_back(Make(Value::kDict));
          break;
        case 's': {
          auto value = Pop(), key = Pop();
          SetItem(Top(), key, value);
          break;
        }
        case 'u': {
          auto items = PopToMark();
          if (items.size() % 2) Fail("odd SETITEMS");
          auto d = Top();
          for (size_t k = 0; k < items.size(); k += 2) SetItem(d, items[k], items[k + 1]);
          break;
        }
        case 'R': {  // REDUCE
          auto args = Pop(), fn = Pop();
          stack_.push_back(Reduce(fn, args));
          break;
        }
        case 0x81: {  // NEWOBJ
          Pop();
          Pop();
          stack_.push_back(Make(Value::kOpaque));
          break;
        }
        case 'b':
          Pop();
          break;     // BUILD: state of an OrderedDict (_metadata) or object, unused
        case 'Q': {  // BINPERSID
          auto pid = Pop();
          stack_.push_back(PersistentLoad(pid));
          break;
        }
        case '0':
          Pop();
          break;
        case '1':
          PopToMark();
          break;
        case '2':
          stack_.push_back(Top());
          break;
        case 0x8f:
          stack_.push_back(Make(Value::kList));
          break;  // EMPTY_SET
        case 0x90:
          PopToMark();
          break;  // ADDITEMS
        default:
          Fail(fmt::format("unsupported pickle opcode 0x{:02x}", op));
      }
    }
  }

 private:
  [[noreturn]] void Fail(const std::string& what) const {
    ThrowInputError("{}: cannot read the checkpoint pickle at byte {}: {}", where_, pos_, what);
  }
  uint8_t U8() {
    if (pos_ >= b_.size()) Fail("unexpected end (truncated file?)");
    return static_cast<uint8_t>(b_[pos_++]);
  }
  std::string_view Take(uint64_t n) {
    if (n > b_.size() - pos_) Fail("unexpected end (truncated file?)");
    std::string_view v = b_.substr(pos_, n);
    pos_ += n;
    return v;
  }
  uint64_t LE(int n) {
    std::string_view d = Take(n);
    uint64_t v = 0;
    for (int k = n - 1; k >= 0; --k) v = (v << 8) | static_cast<uint8_t>(d[k]);
    return v;
  }
  std::string Line() {
    const size_t end = b_.find('\n', pos_);
    if (end == std::string_view::npos) Fail("unterminated GLOBAL");
    std::string v(b_.substr(pos_, end - pos_));
    pos_ = end + 1;
    return v;
  }
  ValuePtr Make(Value::Kind kind) {
    if (arena_.size() >= kMaxValues) Fail(fmt::format("more than {} values", kMaxValues));
    arena_.emplace_back();
    arena_.back().kind = kind;
    return &arena_.back();
  }
  void PushInt(int64_t i) {
    auto v = Make(Value::kInt);
    v->i = i;
    stack_.push_back(v);
  }
  // "module.name". Bounded: STACK_GLOBAL on a DUP of the previous global
  // doubles the name with every 2 bytes of input (85 bytes would ask for 2^40).
  void PushGlobal(const std::string& module, const std::string& name) {
    if (module.size() + name.size() + 1 > kMaxNameLength)
      Fail(fmt::format("a global name longer than {} characters", kMaxNameLength));
    auto v = Make(Value::kGlobal);
    v->s = module + "." + name;
    stack_.push_back(v);
  }
  void PushString(std::string_view s) {
    auto v = Make(Value::kString);
    v->s = std::string(s);
    stack_.push_back(v);
  }
  ValuePtr Pop() {
    if (stack_.empty()) Fail("stack underflow");
    auto v = stack_.back();
    stack_.pop_back();
    return v;
  }
  ValuePtr Top() {
    if (stack_.empty()) Fail("stack underflow");
    return stack_.back();
  }
  // LibTorch's unpickler resizes its memo table to the largest key + 1, so a
  // 4-byte key of 2^27 made it allocate 4.3 GB (fuzz_checkpoint). A pickler
  // numbers its memo entries 0, 1, 2, ...: a key can never exceed the count
  // of values read so far.
  void Put(uint64_t key) {
    if (key >= arena_.size())
      Fail(fmt::format("memo key {} exceeds the {} values read so far", key, arena_.size()));
    memo_[static_cast<int64_t>(key)] = Top();
  }
  ValuePtr Memo(int64_t key) {
    auto it = memo_.find(key);
    if (it == memo_.end()) Fail(fmt::format("unknown memo key {}", key));
    return it->second;
  }
  std::vector<ValuePtr> PopToMark() {
    std::vector<ValuePtr> items;
    while (true) {
      auto v = Pop();
      if (v->kind == Value::kMark) break;
      items.push_back(v);
    }
    return {items.rbegin(), items.rend()};
  }
  void SetItem(const ValuePtr& d, const ValuePtr& key, const ValuePtr& value) {
    if (d->kind != Value::kDict) Fail("SETITEM on a non-dict");
    d->dict.emplace_back(key, value);
  }
  // A tensor's size or stride tuple: up to kMaxTensorDims ints.
  std::vector<int64_t> Ints(const ValuePtr& tuple, const char* what) const {
    if (tuple->kind != Value::kTuple || tuple->items.size() > kMaxTensorDims)
      Fail(fmt::format("bad tensor record: {} is not a tuple of at most {} ints", what,
                       kMaxTensorDims));
    std::vector<int64_t> v;
    for (const auto& item : tuple->items) {
      if (item->kind != Value::kInt)
        Fail(fmt::format("bad tensor record: {} holds a non-int", what));
      v.push_back(item->i);
    }
    return v;
  }
  ValuePtr Reduce(const ValuePtr& fn, const ValuePtr& args) {
    if (fn->kind != Value::kGlobal) return Make(Value::kOpaque);
    if (fn->s == "collections.OrderedDict") return Make(Value::kDict);
    if (fn->s == "torch._utils._rebuild_tensor_v2" || fn->s == "torch._utils._rebuild_tensor") {
      // (storage, storage_offset, size, stride, ...)
      if (args->kind != Value::kTuple || args->items.size() < 4 ||
          args->items[0]->kind != Value::kStorage || args->items[1]->kind != Value::kInt)
        Fail("bad tensor record");
      auto t = Make(Value::kTensor);
      t->tensor.storage_key = args->items[0]->storage_key;
      t->tensor.storage_type = args->items[0]->s;
      t->tensor.storage_numel = args->items[0]->i;
      t->tensor.storage_offset = args->items[1]->i;
      t->tensor.shape = Ints(args->items[2], "size");
      t->tensor.stride = Ints(args->items[3], "stride");
      if (t->tensor.shape.size() != t->tensor.stride.size())
        Fail(fmt::format("bad tensor record: {} sizes but {} strides", t->tensor.shape.size(),
                         t->tensor.stride.size()));
      return t;
    }
    if (fn->s == "torch.jit._pickle.restore_type_tag") {
      // (dict or list, "Dict[str, Tensor]"): torch::pickle_save's typed containers
      if (args->kind == Value::kTuple && !args->items.empty()) return args->items[0];
    }
    if (fn->s == "torch._utils._rebuild_parameter") {
      // (data tensor, requires_grad, backward_hooks)
      if (!args->items.empty() && args->items[0]->kind == Value::kTensor) return args->items[0];
    }
    return Make(Value::kOpaque);
  }
  ValuePtr PersistentLoad(const ValuePtr& pid) {
    // ('storage', torch.<Type>Storage, key, location, numel)
    if (pid->kind != Value::kTuple || pid->items.size() < 3 ||
        pid->items[0]->kind != Value::kString || pid->items[0]->s != "storage" ||
        pid->items[1]->kind != Value::kGlobal || pid->items[2]->kind != Value::kString) {
      Fail("unsupported persistent id");
    }
    auto v = Make(Value::kStorage);
    const std::string& type = pid->items[1]->s;  // "torch.FloatStorage"
    v->s = type.substr(type.rfind('.') + 1);
    v->storage_key = pid->items[2]->s;
    if (pid->items.size() >= 5) {
      if (pid->items[4]->kind != Value::kInt || pid->items[4]->i < 0)
        Fail("persistent id: the storage's element count is not a count");
      v->i = pid->items[4]->i;
    } else {
      v->i = -1;
    }
    return v;
  }

  std::string_view b_;
  std::string where_;
  size_t pos_ = 0;
  std::deque<Value> arena_;
  std::vector<ValuePtr> stack_;
  std::map<int64_t, ValuePtr> memo_;
};

// Appends the tensors of dict `d` (and of the dicts nested in it) to `out`. A
// state_dict is a tree: a dict met twice (a cycle, or shared) or nested deeper
// than kMaxDictDepth is an error, so a 15-byte self-referencing dict cannot
// recurse forever and shared sub-dicts cannot multiply the output.
void Flatten(const Value* d, const std::string& prefix, int depth, std::set<const Value*>& seen,
             std::vector<std::pair<std::string, PickledTensor>>& out, const std::string& where) {
  if (!seen.insert(d).second) {
    ThrowInputError("{}: checkpoint pickle: the dict at \"{}\" is reached twice (a cycle?)", where,
                    prefix);
  }
  if (depth > kMaxDictDepth) {
    ThrowInputError("{}: checkpoint pickle: dicts nested deeper than {} at \"{}\"", where,
                    kMaxDictDepth, prefix.substr(0, 200));
  }
  for (const auto& [key, value] : d->dict) {
    if (key->kind != Value::kString) continue;
    const std::string name = prefix.empty() ? key->s : prefix + "." + key->s;
    if (name.size() > kMaxNameLength) {
      ThrowInputError("{}: checkpoint pickle: a key longer than {} characters", where,
                      kMaxNameLength);
    }
    if (value->kind == Value::kTensor) out.emplace_back(name, value->tensor);
    if (value->kind == Value::kDict) Flatten(value, name, depth + 1, seen, out, where);
  }
}

}  // namespace

std::vector<std::pair<std::string, PickledTensor>> ParseStateDictPickle(std::string_view bytes,
                                                                        const std::string& where) {
  Parser parser(bytes, where);
  ValuePtr root = parser.Run();
  if (root->kind != Value::kDict) ThrowInputError("{}: checkpoint is not a dict of tensors", where);
  std::vector<std::pair<std::string, PickledTensor>> out;
  std::set<const Value*> seen;
  Flatten(root, "", 0, seen, out, where);
  return out;
}

}  // namespace rbpsim::pose
