#include "model_fixture.hpp"

#include "facereg/face/ct_face.hpp"
#include "reg_fixture.hpp"

namespace facereg::test {

const SampleModel& sample_model() {
  static const SampleModel* s = [] {
    auto* r = new SampleModel;
    const auto& ct = prepared_ct();
    r->model = make_ct_model(ct.skin, find_ct_face(ct.skin, r->detector).landmarks);
    return r;
  }();
  return *s;
}

}  // namespace facereg::test
