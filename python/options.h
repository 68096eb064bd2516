// The C++ options structs as Python classes, and their conversion from keyword arguments.
#pragma once

#include <string>

#include <pybind11/pybind11.h>

namespace foeground::python {

// Registers TrackerOptions, FoeOptions, GroundModelOptions, PaperOptions, EgoMotionOptions,
// TrackEvidenceOptions and GeometricOptions: one attribute per C++ field, same name, same
// default (a default-constructed C++ struct), a check() that raises ValueError as the C++
// Check() does, and a constructor taking any of the fields as keyword arguments.
void BindOptions(pybind11::module_& m);

// Sets the attributes of the options object `target` from `values`: each key must be a field of
// it (else TypeError "<what>: unknown option '<key>'"); a dict value for a nested options field
// (GeometricOptions.ego, ...) is applied to that field in turn.
void ApplyOptions(pybind11::handle target, pybind11::handle values, const std::string& what);

// The options struct T described by `value`: None gives the C++ defaults, an instance of T is
// copied, a dict is applied to the defaults with ApplyOptions. Anything else: TypeError.
template <typename T>
T OptionsFrom(pybind11::handle value, const std::string& what) {
  if (value.is_none()) return T();
  if (pybind11::isinstance<T>(value)) return value.cast<T>();
  if (pybind11::isinstance<pybind11::dict>(value)) {
    pybind11::object options = pybind11::cast(T());
    ApplyOptions(options, value, what);
    return options.cast<T>();
  }
  throw pybind11::type_error(
      what + ": expected " +
      pybind11::str(pybind11::type::of<T>().attr("__name__")).cast<std::string>() +
      " or a dict, got " + pybind11::str(value.get_type().attr("__name__")).cast<std::string>());
}

}  // namespace foeground::python
