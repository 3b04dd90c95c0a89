#include "recording/hdf5_support.hpp"

#include <cstring>
#include <sstream>

namespace airec::host::recording::h5 {

void silence_library_errors() {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
}

void Handle::reset() {
  if (id_ >= 0) H5Idec_ref(id_);  // closes the object of whatever kind when its last reference goes
  id_ = H5I_INVALID_HID;
}

Handle checked(hid_t id, const std::string& what) {
  if (id < 0) throw Error(what);
  return Handle(id);
}

void check(herr_t status, const std::string& what) {
  if (status < 0) throw Error(what);
}

Handle bool_type() {
  Handle t = checked(H5Tenum_create(H5T_NATIVE_INT8), "cannot create the boolean type");
  const std::int8_t no = 0, yes = 1;
  check(H5Tenum_insert(t.get(), "FALSE", &no), "cannot create the boolean type");
  check(H5Tenum_insert(t.get(), "TRUE", &yes), "cannot create the boolean type");
  return t;
}

Handle string_type() {
  Handle t = checked(H5Tcopy(H5T_C_S1), "cannot create the string type");
  check(H5Tset_size(t.get(), H5T_VARIABLE), "cannot create the string type");
  check(H5Tset_cset(t.get(), H5T_CSET_UTF8), "cannot create the string type");
  return t;
}

bool exists(hid_t location, const std::string& path) {
  std::string prefix;
  std::stringstream ss(path);
  std::string part;
  while (std::getline(ss, part, '/')) {
    if (part.empty()) continue;
    prefix += (prefix.empty() && path[0] != '/') ? part : "/" + part;
    if (H5Lexists(location, prefix.c_str(), H5P_DEFAULT) <= 0) return false;
  }
  return true;
}

namespace {

void write_attribute(hid_t object, const std::string& name, hid_t type, hid_t space, const void* data) {
  if (H5Aexists(object, name.c_str()) > 0) check(H5Adelete(object, name.c_str()), "cannot replace " + name);
  Handle a = checked(H5Acreate2(object, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT),
                     "cannot create attribute " + name);
  check(H5Awrite(a.get(), type, data), "cannot write attribute " + name);
}

void write_scalar(hid_t object, const std::string& name, hid_t type, const void* data) {
  Handle space = checked(H5Screate(H5S_SCALAR), "cannot create a scalar space");
  write_attribute(object, name, type, space.get(), data);
}

// The attribute if it exists and holds one value.
Handle open_scalar_attribute(hid_t object, const std::string& name) {
  if (H5Aexists(object, name.c_str()) <= 0) return {};
  Handle a(H5Aopen(object, name.c_str(), H5P_DEFAULT));
  if (!a.valid()) return {};
  Handle space(H5Aget_space(a.get()));
  if (!space.valid() || H5Sget_simple_extent_npoints(space.get()) != 1) return {};
  return a;
}

}  // namespace

void write_bool_attribute(hid_t object, const std::string& name, bool value) {
  const std::int8_t v = value ? 1 : 0;
  write_scalar(object, name, bool_type().get(), &v);
}
void write_int_attribute(hid_t object, const std::string& name, std::int64_t value) {
  write_scalar(object, name, H5T_NATIVE_INT64, &value);
}
void write_double_attribute(hid_t object, const std::string& name, double value) {
  write_scalar(object, name, H5T_NATIVE_DOUBLE, &value);
}
void write_string_attribute(hid_t object, const std::string& name, const std::string& value) {
  const char* p = value.c_str();
  write_scalar(object, name, string_type().get(), &p);
}
void write_string_array_attribute(hid_t object, const std::string& name,
                                  const std::vector<std::string>& values) {
  std::vector<const char*> pointers;
  for (const auto& v : values) pointers.push_back(v.c_str());
  const hsize_t n = values.size();
  Handle space = checked(n ? H5Screate_simple(1, &n, nullptr) : H5Screate(H5S_NULL), "cannot create a space");
  if (n == 0) {
    // An empty list (an episode without cameras) is an attribute of the null space: nothing to write, and
    // H5Awrite refuses a null buffer (found by `airec bridge --record` without cameras, 2026-12-22).
    if (H5Aexists(object, name.c_str()) > 0) check(H5Adelete(object, name.c_str()), "cannot replace " + name);
    Handle a =
        checked(H5Acreate2(object, name.c_str(), string_type().get(), space.get(), H5P_DEFAULT, H5P_DEFAULT),
                "cannot create attribute " + name);
    return;
  }
  write_attribute(object, name, string_type().get(), space.get(), pointers.data());
}

std::optional<bool> read_bool_attribute(hid_t object, const std::string& name) {
  Handle a = open_scalar_attribute(object, name);
  if (!a.valid()) return std::nullopt;
  Handle type(H5Aget_type(a.get()));
  const H5T_class_t cls = H5Tget_class(type.get());
  if (cls == H5T_ENUM && H5Tget_size(type.get()) == 1) {
    std::int8_t v = 0;
    if (H5Aread(a.get(), bool_type().get(), &v) < 0) return std::nullopt;  // other enum member names
    return v != 0;
  }
  if (cls == H5T_INTEGER) {
    std::int64_t v = 0;
    if (H5Aread(a.get(), H5T_NATIVE_INT64, &v) < 0) return std::nullopt;
    return v != 0;
  }
  return std::nullopt;
}

std::optional<std::int64_t> read_int_attribute(hid_t object, const std::string& name) {
  Handle a = open_scalar_attribute(object, name);
  if (!a.valid()) return std::nullopt;
  Handle type(H5Aget_type(a.get()));
  if (H5Tget_class(type.get()) != H5T_INTEGER) return std::nullopt;
  std::int64_t v = 0;
  if (H5Aread(a.get(), H5T_NATIVE_INT64, &v) < 0) return std::nullopt;
  return v;
}

std::optional<double> read_double_attribute(hid_t object, const std::string& name) {
  Handle a = open_scalar_attribute(object, name);
  if (!a.valid()) return std::nullopt;
  Handle type(H5Aget_type(a.get()));
  const H5T_class_t cls = H5Tget_class(type.get());
  if (cls != H5T_FLOAT && cls != H5T_INTEGER) return std::nullopt;
  double v = 0;
  if (H5Aread(a.get(), H5T_NATIVE_DOUBLE, &v) < 0) return std::nullopt;
  return v;
}

namespace {
// Reads n strings (variable or fixed length) of attribute `a`.
std::optional<std::vector<std::string>> read_strings(hid_t a, std::size_t n) {
  Handle type(H5Aget_type(a));
  if (H5Tget_class(type.get()) != H5T_STRING) return std::nullopt;
  std::vector<std::string> out;
  if (H5Tis_variable_str(type.get()) > 0) {
    std::vector<char*> pointers(n, nullptr);
    Handle mem = string_type();
    if (H5Aread(a, mem.get(), pointers.data()) < 0) return std::nullopt;
    for (char* p : pointers) {
      out.emplace_back(p ? p : "");
      H5free_memory(p);
    }
    return out;
  }
  const std::size_t size = H5Tget_size(type.get());
  std::vector<char> buffer(size * n + 1, '\0');
  if (H5Aread(a, type.get(), buffer.data()) < 0) return std::nullopt;
  for (std::size_t i = 0; i < n; ++i)
    out.emplace_back(buffer.data() + i * size, strnlen(buffer.data() + i * size, size));
  return out;
}
}  // namespace

std::optional<std::string> read_string_attribute(hid_t object, const std::string& name) {
  Handle a = open_scalar_attribute(object, name);
  if (!a.valid()) return std::nullopt;
  auto v = read_strings(a.get(), 1);
  if (!v) return std::nullopt;
  return v->front();
}

std::optional<std::vector<std::string>> read_string_array_attribute(hid_t object, const std::string& name) {
  if (H5Aexists(object, name.c_str()) <= 0) return std::nullopt;
  Handle a(H5Aopen(object, name.c_str(), H5P_DEFAULT));
  if (!a.valid()) return std::nullopt;
  Handle space(H5Aget_space(a.get()));
  if (H5Sget_simple_extent_type(space.get()) == H5S_NULL) return std::vector<std::string>{};
  if (H5Sget_simple_extent_ndims(space.get()) != 1) return std::nullopt;
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  if (n < 0) return std::nullopt;
  return read_strings(a.get(), static_cast<std::size_t>(n));
}

namespace {
herr_t collect_name(hid_t, const char* name, const void*, void* out) {
  static_cast<std::vector<std::string>*>(out)->emplace_back(name);
  return 0;
}
herr_t collect_link(hid_t, const char* name, const H5L_info_t*, void* out) {
  static_cast<std::vector<std::string>*>(out)->emplace_back(name);
  return 0;
}
}  // namespace

std::vector<std::string> attribute_names(hid_t object) {
  std::vector<std::string> names;
  H5Aiterate2(
      object, H5_INDEX_NAME, H5_ITER_INC, nullptr,
      [](hid_t o, const char* n, const H5A_info_t* i, void* d) { return collect_name(o, n, i, d); }, &names);
  return names;
}

std::vector<std::string> member_names(hid_t group) {
  std::vector<std::string> names;
  H5Literate(group, H5_INDEX_NAME, H5_ITER_INC, nullptr, collect_link, &names);
  return names;
}

}  // namespace airec::host::recording::h5
