// Shared by the registration and tracking tests: the face detector and the sample CT's model
// (skin, CT face landmarks, fine-stage target) made once per test process.
#pragma once

#include "facereg/pipeline/register.hpp"

namespace facereg::test {

struct SampleModel {
  FaceDetector detector;
  CtModel model;
};

const SampleModel& sample_model();

}  // namespace facereg::test
