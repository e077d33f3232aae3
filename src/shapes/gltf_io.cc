#include "shapes/gltf_io.h"

// The Debian libtinygltf is compiled with its stb image support; the
// declarations are kept, only the stb headers (not installed) are skipped.
#define TINYGLTF_NO_INCLUDE_STB_IMAGE
#define TINYGLTF_NO_INCLUDE_STB_IMAGE_WRITE
#include <tiny_gltf.h>

#include <cstdint>
#include <cstring>
#include <sstream>
#include <type_traits>

#include "core/error.h"
#include "shapes/mesh_topology.h"
#include "shapes/param_space.h"

namespace rbpsim::shapes {
namespace {

using nlohmann::json;

json Vec(const Vec3d& v) { return json::array({v.x(), v.y(), v.z()}); }

const char* PartName(Category c, int part) {
  if (part == kPartBody) return c == Category::kLaptop ? "base" : "body";
  switch (c) {
    case Category::kMug:
      return "handle";
    case Category::kLaptop:
      return "lid";
    case Category::kCamera:
      return part == kPartLens ? "lens" : part == kPartGrip ? "grip" : "viewfinder";
    default:
      return "part";
  }
}

tinygltf::Value ToValue(const json& j) {
  switch (j.type()) {
    case json::value_t::object: {
      tinygltf::Value::Object o;
      for (auto it = j.begin(); it != j.end(); ++it) o.emplace(it.key(), ToValue(it.value()));
      return tinygltf::Value(std::move(o));
    }
    case json::value_t::array: {
      tinygltf::Value::Array a;
      for (const json& x : j) a.push_back(ToValue(x));
      return tinygltf::Value(std::move(a));
    }
    case json::value_t::string:
      return tinygltf::Value(j.get<std::string>());
    case json::value_t::boolean:
      return tinygltf::Value(j.get<bool>());
    case json::value_t::number_integer:
    case json::value_t::number_unsigned:
      return tinygltf::Value(j.get<int>());
    case json::value_t::number_float:
      return tinygltf::Value(j.get<double>());
    default:
      return tinygltf::Value();
  }
}

json FromValue(const tinygltf::Value& v) {
  if (v.IsObject()) {
    json o = json::object();
    for (const std::string& key : v.Keys()) o[key] = FromValue(v.Get(key));
    return o;
  }
  if (v.IsArray()) {
    json a = json::array();
    for (size_t i = 0; i < v.ArrayLen(); ++i) a.push_back(FromValue(v.Get(static_cast<int>(i))));
    return a;
  }
  if (v.IsString()) return v.Get<std::string>();
  if (v.IsBool()) return v.Get<bool>();
  if (v.IsInt()) return v.Get<int>();
  if (v.IsNumber()) return v.GetNumberAsDouble();
  return nullptr;
}

template <typename T>
T Field(const json& j, const char* key, const std::string& what) {
  if (!j.is_object() || !j.contains(key)) ThrowInputError("{}: metadata lacks \"{}\"", what, key);
  try {
    return j.at(key).get<T>();
  } catch (const json::exception& e) {
    ThrowInputError("{}: metadata field \"{}\" is malformed: {}", what, key, e.what());
  }
}

Vec3d VecField(const json& j, const char* key, const std::string& what) {
  const auto v = Field<std::vector<double>>(j, key, what);
  if (v.size() != 3) ThrowInputError("{}: metadata field \"{}\" needs 3 numbers", what, key);
  return Vec3d(v[0], v[1], v[2]);
}

void Append(std::vector<unsigned char>* buffer, const void* data, size_t bytes) {
  const auto* p = static_cast<const unsigned char*>(data);
  buffer->insert(buffer->end(), p, p + bytes);
  while (buffer->size() % 4 != 0) buffer->push_back(0);
}

}  // namespace

json InstanceMetadata(const ShapeInstance& inst) {
  json meta;
  meta["format"] = "rbpsim-shape";
  meta["version"] = 1;
  meta["frame"] = "NOCS: bbox centred at the origin, diagonal 1, y up; metres = scale_m * position";
  meta["category"] = std::string(CategoryName(inst.category));
  meta["category_id"] = CategoryId(inst.category);
  meta["family"] = std::string(FamilyName(inst.family));
  json names = json::array();
  for (const ParamSpec& p : ParamSpecs(inst.category)) names.push_back(p.name);
  meta["param_names"] = names;
  meta["params"] = inst.params;
  json named = json::object();  // readable copy; "params" is authoritative
  for (size_t i = 0; i < inst.params.size() && i < names.size(); ++i)
    named[names[i].get<std::string>()] = inst.params[i];
  meta["parameters"] = named;
  meta["scale_m"] = inst.scale;
  meta["size_m"] = Vec(inst.size);
  meta["triangles"] = inst.mesh.NumFaces();
  const DeformationRecord& d = inst.deformation;
  meta["deformation"] = {{"kind", std::string(DeformKindName(d.kind))},
                         {"axis", d.axis},
                         {"gamma_min", d.gamma_min},
                         {"gamma_max", d.gamma_max},
                         {"gamma", Vec(d.gamma)},
                         {"lid_angle_rad", d.lid_angle},
                         {"center", Vec(d.center)},
                         {"diag", d.diag}};
  if (inst.articulation.valid) {
    const Articulation& a = inst.articulation;
    json corners = json::array();
    for (const Vec3d& c : a.lid_corners) corners.push_back(Vec(c));
    meta["articulation"] = {{"hinge", Vec(a.hinge)},
                            {"hinge_axis", Vec(Vec3d::UnitZ())},
                            {"opening_angle_rad", a.opening_angle},
                            {"base_lo", Vec(a.base_lo)},
                            {"base_hi", Vec(a.base_hi)},
                            {"lid_corners", corners}};
  }
  return meta;
}

void ParseInstanceMetadata(const json& meta, const std::string& what, ShapeInstance* inst) {
  if (Field<std::string>(meta, "format", what) != "rbpsim-shape") {
    ThrowInputError("{}: not an rbpsim shape (format field)", what);
  }
  inst->category = ParseCategory(Field<std::string>(meta, "category", what));
  inst->family = ParseFamily(Field<std::string>(meta, "family", what));
  inst->params = Field<std::vector<double>>(meta, "params", what);
  // Imported models (mesh_import.h) carry no parameters.
  if (!inst->params.empty() && inst->params.size() != ParamSpecs(inst->category).size()) {
    ThrowInputError("{}: {} parameters for {} (expected {})", what, inst->params.size(),
                    CategoryName(inst->category), ParamSpecs(inst->category).size());
  }
  inst->scale = Field<double>(meta, "scale_m", what);
  inst->size = VecField(meta, "size_m", what);
  if (!(inst->scale > 0) || !std::isfinite(inst->scale)) {
    ThrowInputError("{}: scale_m must be positive", what);
  }
  const json d = Field<json>(meta, "deformation", what);
  DeformationRecord& r = inst->deformation;
  r.kind = ParseDeformKind(Field<std::string>(d, "kind", what));
  r.axis = Field<int>(d, "axis", what);
  r.gamma_min = Field<double>(d, "gamma_min", what);
  r.gamma_max = Field<double>(d, "gamma_max", what);
  r.gamma = VecField(d, "gamma", what);
  r.lid_angle = Field<double>(d, "lid_angle_rad", what);
  r.center = VecField(d, "center", what);
  r.diag = Field<double>(d, "diag", what);
  inst->articulation = Articulation();
  if (meta.contains("articulation")) {
    const json a = meta.at("articulation");
    Articulation& art = inst->articulation;
    art.valid = true;
    art.hinge = VecField(a, "hinge", what);
    art.opening_angle = Field<double>(a, "opening_angle_rad", what);
    art.base_lo = VecField(a, "base_lo", what);
    art.base_hi = VecField(a, "base_hi", what);
    const auto corners = Field<std::vector<std::vector<double>>>(a, "lid_corners", what);
    if (corners.size() != 8) ThrowInputError("{}: lid_corners needs 8 points", what);
    for (int i = 0; i < 8; ++i) {
      if (corners[i].size() != 3) ThrowInputError("{}: lid corner {} needs 3 numbers", what, i);
      art.lid_corners[i] = Vec3d(corners[i][0], corners[i][1], corners[i][2]);
    }
  }
}

std::string EncodeGlb(const ShapeInstance& inst) {
  RBPSIM_CHECK_EQ(inst.face_part.size(), inst.mesh.NumFaces());
  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = "rbpsim";
  tinygltf::Buffer buffer;

  // Positions.
  Vec3f lo, hi;
  inst.mesh.Bounds(&lo, &hi);
  Append(&buffer.data, inst.mesh.vertices.data(), inst.mesh.NumVertices() * sizeof(Vec3f));
  tinygltf::BufferView pos_view;
  pos_view.buffer = 0;
  pos_view.byteOffset = 0;
  pos_view.byteLength = inst.mesh.NumVertices() * sizeof(Vec3f);
  pos_view.target = TINYGLTF_TARGET_ARRAY_BUFFER;
  model.bufferViews.push_back(pos_view);
  tinygltf::Accessor pos;
  pos.bufferView = 0;
  pos.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
  pos.type = TINYGLTF_TYPE_VEC3;
  pos.count = inst.mesh.NumVertices();
  pos.minValues = {lo.x(), lo.y(), lo.z()};
  pos.maxValues = {hi.x(), hi.y(), hi.z()};
  model.accessors.push_back(pos);

  // One index accessor (and primitive) per part, in increasing part order.
  tinygltf::Mesh mesh;
  const int max_part =
      inst.face_part.empty() ? 0 : *std::max_element(inst.face_part.begin(), inst.face_part.end());
  for (int part = 0; part <= max_part; ++part) {
    std::vector<uint32_t> indices;
    for (size_t i = 0; i < inst.mesh.NumFaces(); ++i) {
      if (inst.face_part[i] != part) continue;
      for (int k = 0; k < 3; ++k) indices.push_back(static_cast<uint32_t>(inst.mesh.faces[i][k]));
    }
    if (indices.empty()) continue;
    tinygltf::BufferView view;
    view.buffer = 0;
    view.byteOffset = buffer.data.size();
    view.byteLength = indices.size() * sizeof(uint32_t);
    view.target = TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER;
    Append(&buffer.data, indices.data(), view.byteLength);
    model.bufferViews.push_back(view);
    tinygltf::Accessor acc;
    acc.bufferView = static_cast<int>(model.bufferViews.size()) - 1;
    acc.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
    acc.type = TINYGLTF_TYPE_SCALAR;
    acc.count = indices.size();
    model.accessors.push_back(acc);
    tinygltf::Primitive prim;
    prim.attributes["POSITION"] = 0;
    prim.indices = static_cast<int>(model.accessors.size()) - 1;
    prim.mode = TINYGLTF_MODE_TRIANGLES;
    prim.extras = ToValue(json{{"part", part}, {"part_name", PartName(inst.category, part)}});
    mesh.primitives.push_back(prim);
  }
  mesh.name = std::string(CategoryName(inst.category));
  model.meshes.push_back(mesh);
  model.buffers.push_back(buffer);
  tinygltf::Node node;
  node.mesh = 0;
  node.name = mesh.name;
  node.extras = ToValue(json{{"rbpsim", InstanceMetadata(inst)}});
  model.nodes.push_back(node);
  tinygltf::Scene scene;
  scene.nodes = {0};
  model.scenes.push_back(scene);
  model.defaultScene = 0;

  std::ostringstream out;
  tinygltf::TinyGLTF writer;
  RBPSIM_CHECK(writer.WriteGltfSceneToStream(&model, out, /*prettyPrint=*/false,
                                             /*writeBinary=*/true));
  return out.str();
}

void WriteGlb(const fs::path& path, const ShapeInstance& instance) {
  WriteFileAtomic(path, EncodeGlb(instance));
}

ShapeInstance ReadGlb(const fs::path& path) { return DecodeGlb(ReadFile(path), path.string()); }

ShapeInstance DecodeGlb(const std::string& bytes, const std::string& what) {
  tinygltf::Model model;
  tinygltf::TinyGLTF loader;
  std::string err, warn;
  if (!loader.LoadBinaryFromMemory(&model, &err, &warn,
                                   reinterpret_cast<const unsigned char*>(bytes.data()),
                                   static_cast<unsigned int>(bytes.size()))) {
    ThrowInputError("{}: not a readable .glb: {}", what, err.empty() ? "parse error" : err);
  }
  if (model.nodes.empty() || model.nodes[0].mesh < 0 ||
      model.nodes[0].mesh >= static_cast<int>(model.meshes.size())) {
    ThrowInputError("{}: no mesh node", what);
  }
  const tinygltf::Node& node = model.nodes[0];
  if (!node.extras.IsObject() || !node.extras.Has("rbpsim")) {
    ThrowInputError("{}: no rbpsim metadata in the node extras (use ImportMesh for other models)",
                    what);
  }
  ShapeInstance inst;
  ParseInstanceMetadata(FromValue(node.extras.Get("rbpsim")), what, &inst);

  // Reads accessor `index` as `count` x `width` elements converted to T.
  auto read = [&](int index, int want_type, auto tag) {
    using T = decltype(tag);
    if (index < 0 || index >= static_cast<int>(model.accessors.size())) {
      ThrowInputError("{}: accessor {} out of range", what, index);
    }
    const tinygltf::Accessor& acc = model.accessors[index];
    if (acc.type != want_type || acc.bufferView < 0 ||
        acc.bufferView >= static_cast<int>(model.bufferViews.size())) {
      ThrowInputError("{}: accessor {} has an unexpected type", what, index);
    }
    const tinygltf::BufferView& view = model.bufferViews[acc.bufferView];
    if (view.buffer < 0 || view.buffer >= static_cast<int>(model.buffers.size())) {
      ThrowInputError("{}: buffer view {} out of range", what, acc.bufferView);
    }
    const int width = want_type == TINYGLTF_TYPE_VEC3 ? 3 : 1;
    const int comp = tinygltf::GetComponentSizeInBytes(static_cast<uint32_t>(acc.componentType));
    const size_t stride = view.byteStride ? view.byteStride : static_cast<size_t>(comp * width);
    const auto& data = model.buffers[view.buffer].data;
    // Overflow-safe: a count near 2^64 / stride used to wrap the end below the
    // buffer size and pass, then reserve() asked for 2^62 elements.
    size_t begin = 0, span = 0, end = 0;
    bool overrun = comp <= 0 || __builtin_add_overflow(view.byteOffset, acc.byteOffset, &begin);
    if (!overrun && acc.count > 0) {
      overrun = __builtin_mul_overflow(stride, acc.count - 1, &span) ||
                __builtin_add_overflow(span, static_cast<size_t>(comp) * width, &span) ||
                __builtin_add_overflow(begin, span, &end) || end > data.size();
    }
    if (overrun) {
      ThrowInputError("{}: accessor {} overruns its buffer", what, index);
    }
    std::vector<T> out;
    out.reserve(acc.count * width);
    for (size_t i = 0; i < acc.count; ++i) {
      for (int k = 0; k < width; ++k) {
        const unsigned char* p = data.data() + begin + i * stride + k * comp;
        switch (acc.componentType) {
          case TINYGLTF_COMPONENT_TYPE_FLOAT: {
            // glTF indices are unsigned integers; a float index cast to
            // int64_t is undefined beyond its range (UBSan, fuzz_glb).
            if constexpr (std::is_integral_v<T>) {
              ThrowInputError("{}: accessor {}: indices must be unsigned integers, not floats",
                              what, index);
            }
            float f;
            std::memcpy(&f, p, 4);
            out.push_back(static_cast<T>(f));
            break;
          }
          case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
            uint32_t u;
            std::memcpy(&u, p, 4);
            out.push_back(static_cast<T>(u));
            break;
          }
          case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
            uint16_t u;
            std::memcpy(&u, p, 2);
            out.push_back(static_cast<T>(u));
            break;
          }
          case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
            out.push_back(static_cast<T>(*p));
            break;
          default:
            ThrowInputError("{}: accessor {} has an unsupported component type", what, index);
        }
      }
    }
    return out;
  };

  std::map<int, int> position_offset;  // POSITION accessor -> first vertex index
  const tinygltf::Mesh& mesh = model.meshes[node.mesh];
  for (size_t pi = 0; pi < mesh.primitives.size(); ++pi) {
    const tinygltf::Primitive& prim = mesh.primitives[pi];
    if (prim.mode != TINYGLTF_MODE_TRIANGLES)
      ThrowInputError("{}: primitive {} is not triangles", what, pi);
    const auto pos_it = prim.attributes.find("POSITION");
    if (pos_it == prim.attributes.end())
      ThrowInputError("{}: primitive {} has no POSITION", what, pi);
    auto [it, fresh] =
        position_offset.emplace(pos_it->second, static_cast<int>(inst.mesh.NumVertices()));
    if (fresh) {
      const std::vector<float> p = read(pos_it->second, TINYGLTF_TYPE_VEC3, float{});
      for (size_t i = 0; i + 2 < p.size(); i += 3)
        inst.mesh.vertices.emplace_back(p[i], p[i + 1], p[i + 2]);
    }
    const int count = model.accessors[pos_it->second].count;
    const std::vector<int64_t> idx = read(prim.indices, TINYGLTF_TYPE_SCALAR, int64_t{});
    if (idx.size() % 3 != 0)
      ThrowInputError("{}: primitive {} index count not a multiple of 3", what, pi);
    int part = static_cast<int>(pi);
    if (prim.extras.IsObject() && prim.extras.Has("part") && prim.extras.Get("part").IsInt()) {
      part = prim.extras.Get("part").Get<int>();
    }
    for (size_t i = 0; i < idx.size(); i += 3) {
      for (int k = 0; k < 3; ++k) {
        if (idx[i + k] >= count) ThrowInputError("{}: index {} out of range", what, idx[i + k]);
      }
      inst.mesh.faces.emplace_back(static_cast<int>(idx[i]) + it->second,
                                   static_cast<int>(idx[i + 1]) + it->second,
                                   static_cast<int>(idx[i + 2]) + it->second);
      inst.face_part.push_back(static_cast<uint8_t>(part));
    }
  }
  inst.mesh.Validate(what);
  return inst;
}

}  // namespace rbpsim::shapes
