// The few pieces of HDF5's C API (Debian's libhdf5-dev 1.10) the recorder and `airec dataset` share: an
// owning handle, errors as exceptions that name the object, attributes by name. For host/src/recording and
// its tests.
#pragma once

#include <hdf5.h>

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace airec::host::recording::h5 {

struct Error : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Turns off HDF5's own error printing (its stack traces on stderr): our callers report errors themselves.
void silence_library_errors();

// Owns one hid_t and closes it with the H5?close of its kind.
class Handle {
 public:
  Handle() = default;
  explicit Handle(hid_t id) : id_(id) {}
  ~Handle() { reset(); }
  Handle(Handle&& o) noexcept : id_(o.id_) { o.id_ = H5I_INVALID_HID; }
  Handle& operator=(Handle&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = o.id_;
      o.id_ = H5I_INVALID_HID;
    }
    return *this;
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  void reset();
  // Gives up ownership (for a close whose status is checked).
  hid_t release() {
    const hid_t id = id_;
    id_ = H5I_INVALID_HID;
    return id;
  }

 private:
  hid_t id_ = H5I_INVALID_HID;
};

// Throws Error(what) when id < 0; else owns id.
Handle checked(hid_t id, const std::string& what);
void check(herr_t status, const std::string& what);

// The HDF5 boolean h5py reads as numpy.bool_: an 8-bit enum {FALSE = 0, TRUE = 1}.
Handle bool_type();
// A variable-length UTF-8 string type (h5py reads it as str).
Handle string_type();

bool exists(hid_t location, const std::string& path);  // every group on the path is checked in turn

void write_bool_attribute(hid_t object, const std::string& name, bool value);
void write_int_attribute(hid_t object, const std::string& name, std::int64_t value);
void write_double_attribute(hid_t object, const std::string& name, double value);
void write_string_attribute(hid_t object, const std::string& name, const std::string& value);
void write_string_array_attribute(hid_t object, const std::string& name,
                                  const std::vector<std::string>& values);

// Readers: nullopt when the attribute is missing or is not of that kind (integer, float, string...).
std::optional<bool> read_bool_attribute(hid_t object, const std::string& name);
std::optional<std::int64_t> read_int_attribute(hid_t object, const std::string& name);
std::optional<double> read_double_attribute(hid_t object, const std::string& name);
std::optional<std::string> read_string_attribute(hid_t object, const std::string& name);
std::optional<std::vector<std::string>> read_string_array_attribute(hid_t object, const std::string& name);
// Names of the attributes of `object`, in creation order when tracked, else by name.
std::vector<std::string> attribute_names(hid_t object);
// Names of the members of group `group`.
std::vector<std::string> member_names(hid_t group);

}  // namespace airec::host::recording::h5
