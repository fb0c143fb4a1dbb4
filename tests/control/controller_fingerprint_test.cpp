// The fingerprint of what Θ means: FNV-1a's published vectors, the canonical layout text, and
// which options change it (the layout) and which do not (gains, adaptation constants, the
// default written out).

#include "ctracc/control/controller_fingerprint.hpp"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <string>

#include "ctracc/control/rule_base_layout.hpp"
#include "ctracc/model/urdf_loader.hpp"

namespace ctracc::control {
namespace {

TEST(Fnv1a64, PublishedTestVectors) {
  // From the FNV reference test suite (Fowler, Noll, Vo).
  EXPECT_EQ(fnv1a64(""), 0xcbf29ce484222325ull);
  EXPECT_EQ(fnv1a64("a"), 0xaf63dc4c8601ec8cull);
  EXPECT_EQ(fnv1a64("foobar"), 0x85944171f73967e8ull);
}

TEST(ControllerFingerprint, CanonicalTextOfTheLayout) {
  CtraccOptions o = paper_options(1);
  RuleBaseOptions base;
  base.inputs = {{FuzzySignal::kPosition, 0, {{-1.0, 1.0}, {0.5}}}};
  base.joints = {0};
  o.rule_bases = {base};
  EXPECT_EQ(controller_layout_text(o),
            "ctracc theta layout 1\n"
            "rule_bases 1\n"
            "rule_base 0 joints 0 inputs 1\n"
            "input 0 signal q joint 0 centres -1p+0 1p+0 sigmas 1p-1 1p-1\n");
  EXPECT_EQ(controller_fingerprint(o),
            fmt::format("fnv1a64:{:016x}", fnv1a64(controller_layout_text(o))));
  EXPECT_EQ(controller_fingerprint(o).size(), 8u + 16u);
}

TEST(ControllerFingerprint, ChangesWithTheLayoutOnly) {
  const CtraccOptions paper = paper_options(2);
  const std::string f = controller_fingerprint(paper);

  CtraccOptions explicit_layout = paper;
  explicit_layout.rule_bases = single_rule_base(2);
  EXPECT_EQ(controller_fingerprint(explicit_layout), f) << "the default resolved";
  CtraccOptions per_label = explicit_layout;
  for (auto& input : per_label.rule_bases[0].inputs) {
    input.membership.sigmas.assign(input.membership.centres.size(), 0.2124);
  }
  EXPECT_EQ(controller_fingerprint(per_label), f) << "one sigma = the same sigma per label";

  CtraccOptions tuned = paper;  // gains and adaptation constants do not shape Θ
  tuned.Kp *= 2.0;
  tuned.Kv *= 1.5;
  tuned.L = 5.0;
  tuned.lambda = 0.1;
  tuned.kappa = 3.0;
  tuned.theta_max = 10.0;
  tuned.xi = 0.5;
  EXPECT_EQ(controller_fingerprint(tuned), f);
  CtraccOptions case2 = paper;
  case2.control_case = ControlCase::kAdaptiveFuzzy;
  EXPECT_EQ(controller_fingerprint(case2), f) << "Cases 2 and 3 share the rule base";

  CtraccOptions case1 = paper;
  case1.control_case = ControlCase::kComputedTorque;
  EXPECT_NE(controller_fingerprint(case1), f);
  CtraccOptions centre = explicit_layout;
  centre.rule_bases[0].inputs[1].membership.centres[4] = 1.01;
  EXPECT_NE(controller_fingerprint(centre), f);
  CtraccOptions sigma = explicit_layout;
  sigma.rule_bases[0].inputs[0].membership.sigmas = {0.2125};
  EXPECT_NE(controller_fingerprint(sigma), f);
  CtraccOptions signal = explicit_layout;
  signal.rule_bases[0].inputs[0].signal = FuzzySignal::kPositionError;
  EXPECT_NE(controller_fingerprint(signal), f);
  CtraccOptions per_joint = paper;
  per_joint.rule_bases = per_joint_rule_bases(2);
  EXPECT_NE(controller_fingerprint(per_joint), f);
  EXPECT_NE(controller_fingerprint(paper_options(3)), controller_fingerprint(paper));
}

TEST(ControllerFingerprint, AControllerHasTheFingerprintOfItsOptions) {
  const model::Chain chain =
      model::load_urdf_file(CTRACC_SOURCE_DIR "/config/urdf/two_link_paper_nominal.urdf");
  CtraccOptions per_joint = paper_options(2);
  per_joint.rule_bases = per_joint_rule_bases(2);
  CtraccOptions computed_torque = paper_options(2);
  computed_torque.control_case = ControlCase::kComputedTorque;
  for (const CtraccOptions& options : {paper_options(2), per_joint, computed_torque}) {
    const Ctracc controller(chain, options);
    EXPECT_EQ(controller_fingerprint(controller), controller_fingerprint(options))
        << controller_layout_text(options);
  }
}

}  // namespace
}  // namespace ctracc::control
