// registration.json's "advice": what would bring the fit's `precision` spread under the limit
// (verdict/advice.hpp), for a clinical researcher re-capturing a refused face.
#pragma once

#include <nlohmann/json.hpp>

#include "facereg/verdict/advice.hpp"

namespace facereg::cli {

nlohmann::json advice_json(const CaptureAdvice& advice);

}  // namespace facereg::cli
