// ct_to_camera as the JSON files hold it: 4 x 4 row-major nested arrays.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "facereg/core/error.hpp"
#include "facereg/core/types.hpp"

namespace facereg::cli {

inline nlohmann::json rigid_json(const Rigid& t) {
  nlohmann::json rows = nlohmann::json::array();
  const Mat4 m = t.matrix();
  for (int r = 0; r < 4; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
  return rows;
}

// `j[key]` as a rigid transform. Throws InputError naming `where` when it is missing or not rigid.
inline Rigid read_rigid(const nlohmann::json& j, const std::string& where, const std::string& key = "ct_to_camera") {
  if (!j.is_object() || !j.contains(key)) throw InputError(where + ": no " + key);
  const auto& m = j[key];
  const std::string shape = where + ": " + key + " must be 4 rows of 4 numbers";
  if (!m.is_array() || m.size() != 4) throw InputError(shape);
  Rigid t = Rigid::Identity();
  for (int r = 0; r < 4; ++r) {
    if (!m[r].is_array() || m[r].size() != 4) throw InputError(shape);
    for (int c = 0; c < 4; ++c) {
      if (!m[r][c].is_number()) throw InputError(shape);
      t.matrix()(r, c) = m[r][c].get<double>();
    }
  }
  const Mat3 rot = t.linear();
  if ((rot * rot.transpose() - Mat3::Identity()).norm() > 1e-4 || rot.determinant() < 0)
    throw InputError(where + ": " + key + " is not a rigid transform");
  return t;
}

}  // namespace facereg::cli
