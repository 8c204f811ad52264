#pragma once
// Checked conversion of the numpy arrays the bindings take: shape and dtype, with errors naming
// the argument, so that a (3, N) array or a boolean mask never passes for (N, 3) numbers. Signs and
// finiteness of particle and contact data are checked by the C++ engine itself.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstdint>
#include <span>
#include <string>

#include "hourglass/core/error.hpp"

namespace hourglass::python {

namespace py = pybind11;
using Doubles = py::array_t<double, py::array::c_style | py::array::forcecast>;
using Int64s = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>;

inline std::string shape_of(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t d = 0; d < a.ndim(); ++d) s += (d ? ", " : "") + std::to_string(a.shape(d));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

inline py::array as_array(const py::handle& obj, const std::string& what) {
  if (obj.is_none()) throw Error(what + ": None is not an array");
  py::array a = py::array::ensure(obj);
  if (!a) throw Error(what + ": cannot be read as a numpy array");
  return a;
}

// Real numbers (float or integer dtype; not bool, complex, strings or objects) as float64.
inline Doubles real_array(const py::handle& obj, const std::string& what) {
  const py::array a = as_array(obj, what);
  const char kind = a.dtype().kind();
  if (kind != 'f' && kind != 'i' && kind != 'u')
    throw Error(what + ": dtype " + py::str(a.dtype()).cast<std::string>() + " is not a real number type (float or integer)");
  return Doubles::ensure(a);
}

inline std::string count_text(py::ssize_t n) { return n < 0 ? std::string("N") : std::to_string(n); }

// Vectors as rows, shape (n, 3); n < 0: any number of rows.
inline Doubles vector_rows(const py::handle& obj, py::ssize_t n, const std::string& what) {
  const Doubles a = real_array(obj, what);
  if (a.ndim() != 2 || a.shape(1) != 3 || (n >= 0 && a.shape(0) != n)) {
    const bool transposed = a.ndim() == 2 && a.shape(0) == 3 && (n < 0 || a.shape(1) == n);
    throw Error(what + ": expected shape (" + count_text(n) + ", 3), got " + shape_of(a) +
                (transposed ? ": a (3, N) array holds the components as rows; pass its transpose (.T)" : ""));
  }
  return a;
}

// One value per item, shape (n,); n < 0: any length.
inline Doubles values(const py::handle& obj, py::ssize_t n, const std::string& what) {
  const Doubles a = real_array(obj, what);
  if (a.ndim() != 1 || (n >= 0 && a.shape(0) != n))
    throw Error(what + ": expected shape (" + count_text(n) + ",), got " + shape_of(a));
  return a;
}

// Integers (ids, indices), shape (n,); a float array is refused rather than truncated.
inline Int64s integers(const py::handle& obj, py::ssize_t n, const std::string& what) {
  const py::array a = as_array(obj, what);
  const char kind = a.dtype().kind();
  if (kind != 'i' && kind != 'u')
    throw Error(what + ": dtype " + py::str(a.dtype()).cast<std::string>() + " is not an integer type");
  if (a.ndim() != 1 || (n >= 0 && a.shape(0) != n))
    throw Error(what + ": expected shape (" + count_text(n) + ",), got " + shape_of(a));
  return Int64s::ensure(a);
}

template <class T>
std::span<const T> span_of(const py::array_t<T, py::array::c_style | py::array::forcecast>& a) {
  return {a.data(), static_cast<std::size_t>(a.size())};
}

}  // namespace hourglass::python
