// f(model) for a default model of every alternative of a std::variant, true when every call
// is: the loop over AnyCamera's models of any_camera.cpp and batch.cpp (no fishproj header
// here, so that each of them includes one alone).
#pragma once

#include <cstddef>
#include <utility>
#include <variant>

template <class Variant, class F, std::size_t... I>
bool each_model(const F& f, std::index_sequence<I...>) {
  return (f(std::variant_alternative_t<I, Variant>()) && ...);
}

template <class Variant, class F>
bool each_model(const F& f) {
  return each_model<Variant>(f, std::make_index_sequence<std::variant_size_v<Variant>>());
}
