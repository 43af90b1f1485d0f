// URDF loading: the default robot's values, and one rejection per structural defect.
//
// Every defect test edits a copy of models/biped6.urdf with helpers that ASSERT the edited
// text was actually found, so a test can never silently parse the unmodified robot. Each
// test checks that parseModel() throws std::invalid_argument whose message names the
// offending link or joint and the defect.

#include <unistd.h>

#include <array>
#include <cstddef>
#include <ostream>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "gaitsweep/model/model.hpp"

namespace gaitsweep {
namespace {

using model::Model;
using model::parseModel;
using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::StartsWith;

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// The default robot's URDF text.
const std::string& defaultUrdf() {
  static const std::string text = readFile(std::string(GAITSWEEP_SOURCE_DIR) + "/models/biped6.urdf");
  return text;
}

std::size_t countOccurrences(const std::string& text, const std::string& pattern) {
  std::size_t n = 0;
  for (std::size_t at = text.find(pattern); at != std::string::npos;
       at = text.find(pattern, at + pattern.size()))
    ++n;
  return n;
}

/// Replaces the one occurrence of `from` in `text`; fails (for ASSERT_TRUE) unless `from`
/// occurs exactly once.
::testing::AssertionResult replaceOnce(std::string& text, const std::string& from,
                                       const std::string& to) {
  const std::size_t n = countOccurrences(text, from);
  if (n != 1)
    return ::testing::AssertionFailure()
           << "pattern '" << from << "' occurs " << n << " times; expected exactly once";
  text.replace(text.find(from), from.size(), to);
  return ::testing::AssertionSuccess();
}

/// The [begin, end) range of the URDF element that opens with `open` (e.g.
/// `<joint name="left_knee"`), up to and including its closing `</joint>` or `</link>`.
::testing::AssertionResult findElement(const std::string& text, const std::string& open,
                                       std::size_t& begin, std::size_t& end) {
  const std::size_t n = countOccurrences(text, open);
  if (n != 1)
    return ::testing::AssertionFailure()
           << "element '" << open << "' occurs " << n << " times; expected exactly once";
  begin = text.find(open);
  const std::string tag = open.substr(1, open.find(' ') - 1);  // "joint" or "link"
  const std::string close = "</" + tag + ">";
  const std::size_t c = text.find(close, begin);
  if (c == std::string::npos)
    return ::testing::AssertionFailure() << "element '" << open << "' is not closed";
  end = c + close.size();
  return ::testing::AssertionSuccess();
}

/// Replaces the one occurrence of `from` inside the element opening with `open`.
::testing::AssertionResult replaceInElement(std::string& text, const std::string& open,
                                            const std::string& from, const std::string& to) {
  std::size_t begin = 0, end = 0;
  if (auto r = findElement(text, open, begin, end); !r) return r;
  std::string element = text.substr(begin, end - begin);
  if (auto r = replaceOnce(element, from, to); !r) return r << " (inside " << open << ")";
  text.replace(begin, end - begin, element);
  return ::testing::AssertionSuccess();
}

/// Removes the whole element opening with `open` (e.g. `<link name="right_foot"`).
::testing::AssertionResult removeElement(std::string& text, const std::string& open) {
  std::size_t begin = 0, end = 0;
  if (auto r = findElement(text, open, begin, end); !r) return r;
  text.erase(begin, end - begin);
  return ::testing::AssertionSuccess();
}

/// Removes the one child element <tag ...>...</tag> (or <tag .../>) of the element opening
/// with `open`.
::testing::AssertionResult removeChild(std::string& text, const std::string& open,
                                       const std::string& tag) {
  std::size_t begin = 0, end = 0;
  if (auto r = findElement(text, open, begin, end); !r) return r;
  const std::string element = text.substr(begin, end - begin);
  const std::string child_open = "<" + tag;
  if (const std::size_t n = countOccurrences(element, child_open + ">") +
                            countOccurrences(element, child_open + " ");
      n != 1)
    return ::testing::AssertionFailure() << "<" << tag << "> occurs " << n << " times in "
                                         << open << "; expected exactly once";
  const std::size_t cb = element.find(child_open);
  const std::string child_close = "</" + tag + ">";
  std::size_t ce = element.find(child_close, cb);
  if (ce != std::string::npos) {
    ce += child_close.size();
  } else {
    ce = element.find("/>", cb);
    if (ce == std::string::npos)
      return ::testing::AssertionFailure() << "<" << tag << "> in " << open << " is not closed";
    ce += 2;
  }
  text.erase(begin + cb, ce - cb);
  return ::testing::AssertionSuccess();
}

/// The message of the std::invalid_argument that parseModel() throws for `text`; records a
/// test failure (and returns a marker) when it does not throw, or throws something else.
std::string parseError(const std::string& text, double gravity = 9.81) {
  try {
    parseModel(text, gravity);
  } catch (const std::invalid_argument& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "parseModel threw a non-invalid_argument exception: " << e.what();
    return "<wrong exception type>";
  } catch (...) {
    ADD_FAILURE() << "parseModel threw a non-std exception";
    return "<wrong exception type>";
  }
  ADD_FAILURE() << "parseModel did not throw";
  return "<no exception>";
}

// An extra revolute joint and link hanging off the left thigh (valid on their own).
const char* const kExtraThighBranch = R"(
  <joint name="left_extra" type="revolute">
    <parent link="left_thigh"/><child link="left_extra_link"/>
    <origin xyz="0 0 -0.20" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.0" upper="1.0" effort="100" velocity="8"/>
  </joint>
  <link name="left_extra_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
  </link>
</robot>)";

// ---------------------------------------------------------------------------------------
// The default robot.

TEST(UrdfLoader, DefaultRobotParsesWithItsValues) {
  const std::string& text = defaultUrdf();
  ASSERT_FALSE(text.empty()) << "cannot read models/biped6.urdf";
  const Model m = parseModel(text);

  EXPECT_EQ(m.name, "biped6");
  EXPECT_DOUBLE_EQ(m.gravity, 9.81);
  EXPECT_EQ(m.urdf_text, text);

  const std::array<std::string, model::kNumJoints> names{
      "left_hip", "left_knee", "left_ankle", "right_hip", "right_knee", "right_ankle"};
  EXPECT_EQ(m.joint_names, names);

  // Limits in q order: hip ±1.6, knee [0, 2.4], ankle ±1; velocity 8; effort 200/250/120.
  const double lower[3] = {-1.6, 0.0, -1.0}, upper[3] = {1.6, 2.4, 1.0};
  const double effort[3] = {200.0, 250.0, 120.0};
  for (int j = 0; j < model::kNumJoints; ++j) {
    SCOPED_TRACE("joint " + m.joint_names[j]);
    EXPECT_DOUBLE_EQ(m.limits[j].lower, lower[j % 3]);
    EXPECT_DOUBLE_EQ(m.limits[j].upper, upper[j % 3]);
    EXPECT_DOUBLE_EQ(m.limits[j].velocity, 8.0);
    EXPECT_DOUBLE_EQ(m.limits[j].effort, effort[j % 3]);
  }

  // Bodies in chain order: stance foot … pelvis … swing foot.
  const char* const links[model::kNumBodies] = {"left_foot",   "left_shank",  "left_thigh",
                                                "pelvis",      "right_thigh", "right_shank",
                                                "right_foot"};
  const double masses[model::kNumBodies] = {1.0, 3.0, 5.0, 30.0, 5.0, 3.0, 1.0};
  for (int b = 0; b < model::kNumBodies; ++b) {
    SCOPED_TRACE("body " + std::to_string(b));
    EXPECT_EQ(m.bodies[b].link, links[b]);
    EXPECT_DOUBLE_EQ(m.bodies[b].mass, masses[b]);
  }
  EXPECT_DOUBLE_EQ(m.total_mass, 48.0);
  EXPECT_DOUBLE_EQ(m.bodies[model::body::kBase].com.x(), 0.0);
  EXPECT_DOUBLE_EQ(m.bodies[model::body::kBase].com.y(), 0.25);  // (x, z): z is .y()
  EXPECT_DOUBLE_EQ(m.bodies[model::body::kBase].inertia, 1.2);
  EXPECT_DOUBLE_EQ(m.bodies[model::body::kStanceFoot].com.x(), 0.03);
  EXPECT_DOUBLE_EQ(m.bodies[model::body::kStanceFoot].com.y(), -0.04);

  // Sole: box at x 0.04, z -0.06, size 0.22 x 0.04 → heel -0.07, toe 0.15, z -0.08.
  EXPECT_NEAR(m.sole.heel_x, -0.07, 1e-12);
  EXPECT_NEAR(m.sole.toe_x, 0.15, 1e-12);
  EXPECT_NEAR(m.sole.z, -0.08, 1e-12);

  const std::array<int, model::kNumJoints> swap{3, 4, 5, 0, 1, 2};
  EXPECT_EQ(m.leg_swap, swap);
  Eigen::Matrix<double, 6, 1> q;
  q << 1, 2, 3, 4, 5, 6;
  Eigen::Matrix<double, 6, 1> sq;
  sq << 4, 5, 6, 1, 2, 3;
  EXPECT_EQ(m.swapLegs(q), sq);

  // Chain: stance leg reversed (ankle, knee, hip = q 2, 1, 0), swing leg forward (q 3, 4, 5).
  const int q_index[model::kNumJoints] = {2, 1, 0, 3, 4, 5};
  for (int k = 0; k < model::kNumJoints; ++k) {
    SCOPED_TRACE("chain joint " + std::to_string(k));
    EXPECT_EQ(m.chain[k].reversed, k < 3);
    EXPECT_EQ(m.chain[k].q_index, q_index[k]);
    EXPECT_DOUBLE_EQ(m.chain[k].axis_sign, 1.0);
    EXPECT_DOUBLE_EQ(m.chain[k].origin_pitch, 0.0);
  }
  EXPECT_DOUBLE_EQ(m.chain[3].origin.y(), 0.0);   // hip at the pelvis origin
  EXPECT_DOUBLE_EQ(m.chain[4].origin.y(), -0.4);  // knee 0.40 below the hip

  // The hash identifies the text.
  EXPECT_EQ(m.urdf_hash, model::fnv1a64(text));
  EXPECT_EQ(parseModel(text).urdf_hash, m.urdf_hash);
  std::string changed = text;
  ASSERT_TRUE(replaceOnce(changed, "<robot name=\"biped6\">", "<robot name=\"biped6\"> "));
  const Model m2 = parseModel(changed);
  EXPECT_NE(m2.urdf_hash, m.urdf_hash);
}

TEST(UrdfLoader, LoadModelReadsTheFile) {
  const Model m = model::loadModel(std::string(GAITSWEEP_SOURCE_DIR) + "/models/biped6.urdf");
  EXPECT_EQ(m.urdf_hash, model::fnv1a64(defaultUrdf()));
  EXPECT_DOUBLE_EQ(model::loadModel(std::string(GAITSWEEP_SOURCE_DIR) + "/models/biped6.urdf", 3.7).gravity, 3.7);
}

TEST(UrdfLoader, Fnv1a64MatchesTheReferenceVectors) {
  EXPECT_EQ(model::fnv1a64(""), 0xcbf29ce484222325ull);
  EXPECT_EQ(model::fnv1a64("a"), 0xaf63dc4c8601ec8cull);
  EXPECT_EQ(model::fnv1a64("foobar"), 0x85944171f73967e8ull);
}

// ---------------------------------------------------------------------------------------
// Reading failures.

TEST(UrdfLoader, MissingFileNamesThePath) {
  try {
    model::loadModel("does/not/exist.urdf");
    FAIL() << "loadModel did not throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), AllOf(HasSubstr("does/not/exist.urdf"), HasSubstr("cannot read")));
  }
}

TEST(UrdfLoader, MalformedXmlIsAParseError) {
  EXPECT_THAT(parseError("this is <not xml"), StartsWith("URDF: parse error: "));
  EXPECT_THAT(parseError(""), StartsWith("URDF: parse error: "));
  // Truncated document.
  EXPECT_THAT(parseError(defaultUrdf().substr(0, defaultUrdf().size() / 2)),
              StartsWith("URDF: parse error: "));
}

TEST(UrdfLoader, XmlThatIsNotAUrdfIsAParseError) {
  EXPECT_THAT(parseError("<?xml version=\"1.0\"?><mesh><vertex/></mesh>"),
              AllOf(StartsWith("URDF: parse error: "), HasSubstr("robot")));
}

TEST(UrdfLoader, NonPositiveGravityIsRejected) {
  EXPECT_THAT(parseError(defaultUrdf(), 0.0), AllOf(HasSubstr("gravity 0"), HasSubstr("positive")));
  EXPECT_THAT(parseError(defaultUrdf(), -9.81), HasSubstr("gravity -9.81"));
}

// ---------------------------------------------------------------------------------------
// Structural defects, one per test.

TEST(UrdfLoader, FiveJointsAreRejected) {
  std::string text = defaultUrdf();
  ASSERT_TRUE(removeElement(text, "<joint name=\"right_ankle\""));
  ASSERT_TRUE(removeElement(text, "<link name=\"right_foot\""));
  EXPECT_THAT(parseError(text), AllOf(HasSubstr("found 5 joints"), HasSubstr("exactly 6")));
}

TEST(UrdfLoader, SevenJointsAreRejected) {
  // A 7th joint makes the joint count the first check that fires, even though it is also a
  // branch on the thigh.
  std::string text = defaultUrdf();
  ASSERT_TRUE(replaceOnce(text, "</robot>", kExtraThighBranch));
  EXPECT_THAT(parseError(text), AllOf(HasSubstr("found 7 joints"), HasSubstr("exactly 6")));
}

TEST(UrdfLoader, NonPitchAxisIsRejected) {
  std::string text = defaultUrdf();
  ASSERT_TRUE(replaceInElement(text, "<joint name=\"left_knee\"", "<axis xyz=\"0 1 0\"/>",
                               "<axis xyz=\"1 0 0\"/>"));
  EXPECT_THAT(parseError(text), AllOf(HasSubstr("joint 'left_knee'"), HasSubstr("axis (1 0 0)"),
                                      HasSubstr("not a pitch axis")));
}

TEST(UrdfLoader, TiltedAxisIsRejected) {
  std::string text = defaultUrdf();
  ASSERT_TRUE(replaceInElement(text, "<joint name=\"right_ankle\"", "<axis xyz=\"0 1 0\"/>",
                               "<axis xyz=\"0 1 0.1\"/>"));
  EXPECT_THAT(parseError(text),
              AllOf(HasSubstr("joint 'right_ankle'"), HasSubstr("not a pitch axis")));
}

TEST(UrdfLoader, MissingLimitIsRejectedByUrdfdom) {
  // urdfdom itself refuses a revolute joint without <limit>; the loader reports urdfdom's
  // reason, which names the joint.
  std::string text = defaultUrdf();
  ASSERT_TRUE(removeChild(text, "<joint name=\"left_knee\"", "limit"));
  EXPECT_THAT(parseError(text), AllOf(StartsWith("URDF: parse error: "), HasSubstr("left_knee"),
                                      HasSubstr("does not specify limits")));
}

struct LimitCase {
  const char* name;       // test name suffix
  const char* joint;      // joint to edit
  const char* from;       // attribute text in the joint's <limit>
  const char* to;         // replacement
  const char* expected;   // distinctive part of the message
};

void PrintTo(const LimitCase& c, std::ostream* os) {
  *os << c.joint << ": " << c.from << " -> " << c.to;
}

class InvalidLimit : public ::testing::TestWithParam<LimitCase> {};

TEST_P(InvalidLimit, IsRejectedNamingTheJoint) {
  const LimitCase& c = GetParam();
  std::string text = defaultUrdf();
  ASSERT_TRUE(
      replaceInElement(text, std::string("<joint name=\"") + c.joint + "\"", c.from, c.to));
  EXPECT_THAT(parseError(text),
              AllOf(HasSubstr(std::string("joint '") + c.joint + "'"), HasSubstr(c.expected)));
}

INSTANTIATE_TEST_SUITE_P(
    UrdfLoader, InvalidLimit,
    ::testing::Values(
        LimitCase{"ZeroEffort", "right_knee", "effort=\"250\"", "effort=\"0\"",
                  "limit effort 0; it must be positive"},
        LimitCase{"NegativeEffort", "left_hip", "effort=\"200\"", "effort=\"-5\"",
                  "limit effort -5; it must be positive"},
        LimitCase{"ZeroVelocity", "left_ankle", "velocity=\"8\"", "velocity=\"0\"",
                  "limit velocity 0; it must be positive"},
        LimitCase{"LowerEqualsUpper", "right_hip", "lower=\"-1.6\"", "lower=\"1.6\"",
                  "limit lower 1.6 >= upper 1.6"},
        LimitCase{"LowerAboveUpper", "left_knee", "lower=\"0.0\"", "lower=\"2.5\"",
                  "limit lower 2.5 >= upper 2.4"}),
    [](const ::testing::TestParamInfo<LimitCase>& info) { return std::string(info.param.name); });

TEST(UrdfLoader, MissingInertialIsRejected) {
  std::string text = defaultUrdf();
  ASSERT_TRUE(removeChild(text, "<link name=\"left_shank\"", "inertial"));
  EXPECT_THAT(parseError(text),
              AllOf(HasSubstr("link 'left_shank'"), HasSubstr("has no <inertial>")));
}

TEST(UrdfLoader, MissingInertialOnTheBaseIsRejected) {
  std::string text = defaultUrdf();
  ASSERT_TRUE(removeChild(text, "<link name=\"pelvis\"", "inertial"));
  EXPECT_THAT(parseError(text), AllOf(HasSubstr("link 'pelvis'"), HasSubstr("has no <inertial>")));
}

TEST(UrdfLoader, ZeroMassIsRejected) {
  std::string text = defaultUrdf();
  ASSERT_TRUE(replaceInElement(text, "<link name=\"right_shank\"", "<mass value=\"3.0\"/>",
                               "<mass value=\"0\"/>"));
  EXPECT_THAT(parseError(text), AllOf(HasSubstr("link 'right_shank'"), HasSubstr("mass 0"),
                                      HasSubstr("must be positive")));
}

TEST(UrdfLoader, NegativeMassIsRejected) {
  std::string text = defaultUrdf();
  ASSERT_TRUE(replaceInElement(text, "<link name=\"pelvis\"", "<mass value=\"30.0\"/>",
                               "<mass value=\"-30\"/>"));
  EXPECT_THAT(parseError(text), AllOf(HasSubstr("link 'pelvis'"), HasSubstr("mass -30"),
                                      HasSubstr("must be positive")));
}

TEST(UrdfLoader, NonPositiveInertiaIsRejected) {
  std::string text = defaultUrdf();
  ASSERT_TRUE(replaceInElement(text, "<link name=\"left_thigh\"", "iyy=\"0.095\"", "iyy=\"0\""));
  EXPECT_THAT(parseError(text), AllOf(HasSubstr("link 'left_thigh'"), HasSubstr("inertia iyy 0"),
                                      HasSubstr("must be positive")));
}

TEST(UrdfLoader, AbsurdMassesInertiasAndLimitsAreRejected) {
  const struct {
    const char* element;
    const char* from;
    const char* to;
    const char* expected;
  } cases[] = {
      {"<link name=\"pelvis\"", "<mass value=\"30.0\"/>", "<mass value=\"1e308\"/>", "must be in (0, 10000] kg"},
      {"<link name=\"pelvis\"", "ixx=\"1.1\"", "ixx=\"-1\"", "inertia ixx -1; a moment of inertia is >= 0"},
      {"<link name=\"left_thigh\"", "iyy=\"0.095\"", "iyy=\"1e300\"", "entries must be finite"},
      {"<link name=\"left_thigh\"", "ixx=\"0.095\"", "ixx=\"5\"", "principal moments"},
      {"<joint name=\"left_hip\"", "effort=\"200\"", "effort=\"1e12\"", "must be in (0, 100000] N m"},
      {"<joint name=\"left_hip\"", "velocity=\"8\"", "velocity=\"1e9\"", "must be in (0, 1000] rad/s"},
      {"<joint name=\"left_hip\"", "lower=\"-1.6\"", "lower=\"-1e9\"", "within [-2 pi, 2 pi] rad"},
  };
  for (const auto& c : cases) {
    std::string text = defaultUrdf();
    ASSERT_TRUE(replaceInElement(text, c.element, c.from, c.to)) << c.to;
    if (std::string(c.element).find("left_") != std::string::npos) {  // keep the legs identical
      std::string right = std::string(c.element);
      right.replace(right.find("left_"), 5, "right_");
      ASSERT_TRUE(replaceInElement(text, right, c.from, c.to)) << c.to;
    }
    EXPECT_THAT(parseError(text), HasSubstr(c.expected)) << c.to;
  }
}

TEST(UrdfLoader, EmptyDirectoryAndBinaryFilesNameThePath) {
  const std::string dir = ::testing::TempDir() + "urdf-" + std::to_string(getpid());
  std::filesystem::create_directories(dir);
  std::ofstream(dir + "/empty.urdf").close();
  std::ofstream(dir + "/binary.urdf", std::ios::binary) << std::string("\x7f" "ELF\0\0\x01", 7);
  const auto message = [](const std::string& path) {
    try {
      model::loadModel(path);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(message(dir + "/empty.urdf"), "URDF '" + dir + "/empty.urdf': the file is empty");
  EXPECT_EQ(message(dir), "URDF '" + dir + "' is a directory, not a file");
  EXPECT_THAT(message(dir + "/binary.urdf"), HasSubstr("URDF '" + dir + "/binary.urdf': the file is binary"));
  std::ofstream(dir + "/bad.urdf") << "<robot name=\"x\">";
  EXPECT_THAT(message(dir + "/bad.urdf"), StartsWith("URDF '" + dir + "/bad.urdf': parse error"));
  std::filesystem::remove_all(dir);
}

TEST(UrdfLoader, BranchOnAThighIsRejected) {
  // The joint count is checked before the tree shape, so the extra joint on the left thigh
  // is balanced by removing the right ankle: 6 joints, every one valid. The left leg is
  // followed first (hips are ordered by name), so the branch is what is reported.
  std::string text = defaultUrdf();
  ASSERT_TRUE(replaceOnce(text, "</robot>", kExtraThighBranch));
  ASSERT_TRUE(removeElement(text, "<joint name=\"right_ankle\""));
  ASSERT_TRUE(removeElement(text, "<link name=\"right_foot\""));
  EXPECT_THAT(parseError(text),
              AllOf(HasSubstr("link 'left_thigh'"), HasSubstr("has 2 child joint(s)"),
                    HasSubstr("left_extra"), HasSubstr("left_knee"),
                    HasSubstr("a branch where a chain is expected")));
}

TEST(UrdfLoader, ShortLegIsRejected) {
  // The left ankle re-attached to the thigh: still 6 joints, but the thigh branches and the
  // shank ends the leg.
  std::string text = defaultUrdf();
  ASSERT_TRUE(replaceInElement(text, "<joint name=\"left_ankle\"", "<parent link=\"left_shank\"/>",
                               "<parent link=\"left_thigh\"/>"));
  EXPECT_THAT(parseError(text), AllOf(HasSubstr("link 'left_thigh'"), HasSubstr("has 2 child"),
                                      HasSubstr("a branch where a chain is expected")));
}

TEST(UrdfLoader, BaseWithThreeLegsIsRejected) {
  // A third chain on the pelvis (6 joints: the right ankle moved to the pelvis).
  std::string text = defaultUrdf();
  ASSERT_TRUE(replaceInElement(text, "<joint name=\"right_ankle\"",
                               "<parent link=\"right_shank\"/>", "<parent link=\"pelvis\"/>"));
  EXPECT_THAT(parseError(text), AllOf(HasSubstr("root link 'pelvis'"), HasSubstr("has 3 child"),
                                      HasSubstr("exactly two")));
}

TEST(UrdfLoader, FixedJointIsRejected) {
  std::string text = defaultUrdf();
  ASSERT_TRUE(replaceOnce(text, "<joint name=\"right_knee\" type=\"revolute\">",
                          "<joint name=\"right_knee\" type=\"fixed\">"));
  EXPECT_THAT(parseError(text), AllOf(HasSubstr("joint 'right_knee'"),
                                      HasSubstr("has type 'fixed'"), HasSubstr("revolute")));
}

TEST(UrdfLoader, ContinuousJointIsRejected) {
  std::string text = defaultUrdf();
  ASSERT_TRUE(replaceOnce(text, "<joint name=\"left_hip\" type=\"revolute\">",
                          "<joint name=\"left_hip\" type=\"continuous\">"));
  EXPECT_THAT(parseError(text), AllOf(HasSubstr("joint 'left_hip'"),
                                      HasSubstr("has type 'continuous'"), HasSubstr("revolute")));
}

TEST(UrdfLoader, OriginRollIsRejected) {
  std::string text = defaultUrdf();
  ASSERT_TRUE(replaceInElement(text, "<joint name=\"left_knee\"", "rpy=\"0 0 0\"",
                               "rpy=\"0.1 0 0\""));
  EXPECT_THAT(parseError(text),
              AllOf(HasSubstr("joint 'left_knee'"), HasSubstr("origin rpy (0.1 "),
                    HasSubstr("out of the sagittal plane")));
}

TEST(UrdfLoader, OriginYawIsRejected) {
  std::string text = defaultUrdf();
  ASSERT_TRUE(replaceInElement(text, "<joint name=\"right_hip\"", "rpy=\"0 0 0\"",
                               "rpy=\"0 0 0.2\""));
  EXPECT_THAT(parseError(text), AllOf(HasSubstr("joint 'right_hip'"),
                                      HasSubstr("out of the sagittal plane")));
}

TEST(UrdfLoader, FootWithoutCollisionIsRejected) {
  std::string text = defaultUrdf();
  ASSERT_TRUE(removeChild(text, "<link name=\"right_foot\"", "collision"));
  EXPECT_THAT(parseError(text), AllOf(HasSubstr("link 'right_foot'"),
                                      HasSubstr("needs a <collision> box")));
}

TEST(UrdfLoader, FootWithCylinderCollisionIsRejected) {
  std::string text = defaultUrdf();
  ASSERT_TRUE(replaceInElement(
      text, "<link name=\"left_foot\"",
      "<collision><origin xyz=\"0.04 0 -0.06\"/><geometry><box size=\"0.22 0.10 0.04\"/>",
      "<collision><origin xyz=\"0.04 0 -0.06\"/><geometry><cylinder radius=\"0.02\" "
      "length=\"0.22\"/>"));
  EXPECT_THAT(parseError(text), AllOf(HasSubstr("link 'left_foot'"),
                                      HasSubstr("needs a <collision> box")));
}

TEST(UrdfLoader, RotatedSoleBoxIsRejected) {
  std::string text = defaultUrdf();
  ASSERT_TRUE(replaceInElement(text, "<link name=\"left_foot\"",
                               "<collision><origin xyz=\"0.04 0 -0.06\"/>",
                               "<collision><origin xyz=\"0.04 0 -0.06\" rpy=\"0 0.1 0\"/>"));
  EXPECT_THAT(parseError(text), AllOf(HasSubstr("link 'left_foot'"), HasSubstr("rotated")));
}

TEST(UrdfLoader, SoleAboveTheAnkleIsRejected) {
  std::string text = defaultUrdf();
  for (const char* foot : {"<link name=\"left_foot\"", "<link name=\"right_foot\""})
    ASSERT_TRUE(replaceInElement(text, foot, "<collision><origin xyz=\"0.04 0 -0.06\"/>",
                                 "<collision><origin xyz=\"0.04 0 0.06\"/>"));
  EXPECT_THAT(parseError(text), AllOf(HasSubstr("link 'left_foot'"), HasSubstr("sole at z = 0.04"),
                                      HasSubstr("not below the ankle")));
}

TEST(UrdfLoader, LegsWithDifferentThighMassAreRejected) {
  std::string text = defaultUrdf();
  ASSERT_TRUE(replaceInElement(text, "<link name=\"right_thigh\"", "<mass value=\"5.0\"/>",
                               "<mass value=\"5.5\"/>"));
  EXPECT_THAT(parseError(text),
              AllOf(HasSubstr("legs differ"), HasSubstr("mass is 5 at 'left_thigh'"),
                    HasSubstr("5.5 at 'right_thigh'")));
}

TEST(UrdfLoader, LegsWithDifferentKneeLimitsAreRejected) {
  std::string text = defaultUrdf();
  ASSERT_TRUE(replaceInElement(text, "<joint name=\"right_knee\"", "upper=\"2.4\"",
                               "upper=\"2.2\""));
  EXPECT_THAT(parseError(text), AllOf(HasSubstr("legs differ"), HasSubstr("upper limit"),
                                      HasSubstr("'left_knee'"), HasSubstr("'right_knee'")));
}

TEST(UrdfLoader, LegsWithDifferentSolesAreRejected) {
  std::string text = defaultUrdf();
  ASSERT_TRUE(replaceInElement(text, "<link name=\"right_foot\"",
                               "<collision><origin xyz=\"0.04 0 -0.06\"/>",
                               "<collision><origin xyz=\"0.05 0 -0.06\"/>"));
  EXPECT_THAT(parseError(text), AllOf(HasSubstr("legs differ"), HasSubstr("sole heel"),
                                      HasSubstr("'left_foot'"), HasSubstr("'right_foot'")));
}

TEST(UrdfLoader, LegsWithDifferentJointOriginPitchAreRejected) {
  // A pitched joint origin is allowed, but only the same on both legs: the leg-swapped
  // cyclic gait needs identical legs.
  std::string text = defaultUrdf();
  ASSERT_TRUE(replaceInElement(text, "<joint name=\"right_knee\"", "rpy=\"0 0 0\"",
                               "rpy=\"0 0.2 0\""));
  EXPECT_THAT(parseError(text), AllOf(HasSubstr("legs differ"), HasSubstr("'left_knee'"),
                                      HasSubstr("'right_knee'")));
}

TEST(UrdfLoader, SamePitchedOriginOnBothLegsIsAccepted) {
  std::string text = defaultUrdf();
  for (const char* knee : {"<joint name=\"left_knee\"", "<joint name=\"right_knee\""})
    ASSERT_TRUE(replaceInElement(text, knee, "rpy=\"0 0 0\"", "rpy=\"0 0.2 0\""));
  const Model m = parseModel(text);
  EXPECT_NEAR(m.chain[1].origin_pitch, 0.2, 1e-12);  // stance knee
  EXPECT_NEAR(m.chain[4].origin_pitch, 0.2, 1e-12);  // swing knee
}

}  // namespace
}  // namespace gaitsweep
