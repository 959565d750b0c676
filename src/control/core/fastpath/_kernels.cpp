// Compiled hot path of the control loop: the same arithmetic as the Python implementations in
// control/core/adaptive.py, control/core/guidance.py and control/sim/plants/, on Pinocchio's C++
// templates (header-only, the headers of the installed `pin` wheel), one call per control period
// instead of dozens of Python/numpy calls.
//
// The Python classes own the options, the checks and the errors users see.  The kernels check
// again, as the last line: every size, index, frame id, array layout and scalar they are handed
// (section "Argument checks" below) is validated before any memory is touched, and a bad one
// raises a Python exception (std::invalid_argument → ValueError, std::out_of_range → IndexError,
// py::type_error → TypeError) naming the argument and what was expected, so that no call from
// Python can crash the interpreter (tests/test_kernel_safety.py fuzzes them, also under
// AddressSanitizer).
// Every kernel receives its Pinocchio model as the description control.core.fastpath.model_spec
// writes, rebuilt here into a pinocchio::Model, so the C++ side holds exactly the Python model.
// The tests compare each kernel with the Python path it replaces (tests/test_fastpath.py).
//
// The contract with the Python side (flag bits, output layouts, mode codes, sizes) is the
// namespace `contract` below, exported by PYBIND11_MODULE; control.core.fastpath reads it from
// there (tests/test_fastpath.py checks that its fallbacks equal these definitions).

#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/regressor.hpp>
#if __has_include(<pinocchio/multibody.hpp>)  // Pinocchio 4: the umbrella headers
#include <pinocchio/multibody.hpp>
#include <pinocchio/spatial.hpp>
#else  // Pinocchio 3
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/multibody/data.hpp>
#include <pinocchio/multibody/model.hpp>
#include <pinocchio/spatial/explog.hpp>
#include <pinocchio/spatial/skew.hpp>
#endif

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <cstring>
#include <sstream>
#include <stdexcept>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

namespace py = pybind11;
using Eigen::MatrixXd;
using Eigen::VectorXd;
using RowMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using CVec = Eigen::Ref<const VectorXd>;
using CMat3 = Eigen::Ref<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>;
using pinocchio::Data;
using pinocchio::Model;

namespace {

// ---------------------------------------------------------------------------------------------
// The contract with the Python side (exported as module attributes; see PYBIND11_MODULE)
// ---------------------------------------------------------------------------------------------

namespace contract {
// model spec (control.core.fastpath.model_spec): columns per joint placement [R row-major | t]
// and per body inertia (Pinocchio's dynamic parameters)
constexpr int PLACEMENT_SIZE = 12;
constexpr int INERTIA_SIZE = 10;
// joint type codes of the model spec
constexpr int JOINT_RX = 0, JOINT_RY = 1, JOINT_RZ = 2, JOINT_PX = 3, JOINT_PY = 4, JOINT_PZ = 5;
constexpr int JOINT_REVOLUTE_UNALIGNED = 6, JOINT_PRISMATIC_UNALIGNED = 7;

// AdaptiveKernel.step (and the controller half of cartesian_step): returned flags
constexpr int A_NONFINITE = 1 << 0;  // a non-finite input or demand: nothing updated, the caller raises
constexpr int A_SATURATED = 1 << 1;  // at least one joint's demand exceeded its effort limit
// AdaptiveKernel: the rows of `out` (n columns each); ROWS_PLAIN rows without the subnet
// torques, ROWS_SUBNETS with them (record), ROWS_SUBNETS_NN with the learned residual too
constexpr int ROW_E = 0, ROW_DE = 1, ROW_R = 2, ROW_TAU = 3, ROW_DEMAND = 4, ROW_SATURATED = 5;
constexpr int ROW_INERTIA = 6, ROW_CORIOLIS = 7, ROW_GRAVITY = 8, ROW_FRICTION = 9, ROW_FEEDBACK = 10,
              ROW_NN = 11;
constexpr int ROWS_PLAIN = 6, ROWS_SUBNETS = 11, ROWS_SUBNETS_NN = 12;

// GuidanceKernel.update: returned flags (the GuidanceStatus bits below G_STATUS_MASK)
constexpr int G_NEAR_SINGULAR = 1;      // GuidanceStatus.NEAR_SINGULAR
constexpr int G_JOINT_LIMIT = 2;        // GuidanceStatus.JOINT_LIMIT (which joints: column X_LIMITED)
constexpr int G_STATUS_MASK = 0xFF;     // the GuidanceStatus bits of the flags
constexpr int G_NONFINITE = 1 << 8;     // the task error, rates or joint targets are not finite: X not written
constexpr int G_REDIRECT = 1 << 9;      // limits="redirect" and a joint predicted out: Python re-solves
// GuidanceKernel: the columns of X (n rows): e_θ, q̇_d, q̈_d and 1.0 for a joint limited (clamp)
constexpr int X_E = 0, X_DQ = 1, X_DDQ = 2, X_LIMITED = 3, X_COLS = 4;
// GuidanceKernel: the entries of `info`
constexpr int INFO_SIGMA = 0, INFO_DAMPING = 1, INFO_MANIPULABILITY = 2, INFO_RESIDUAL = 3, INFO_SIZE = 4;
// GuidanceKernel constructor codes: the task weighting and the joint-limit mode
constexpr int WEIGHTING_NONE = 0, WEIGHTING_MATRIX = 1, WEIGHTING_ERROR_ONLY = 2;
constexpr int LIMITS_OFF = 0, LIMITS_CLAMP = 1, LIMITS_REDIRECT = 2;

// PlantKernel.advance: returned flag
constexpr int P_NONFINITE = 1;  // the new state is not finite (the caller keeps the old one)
// PlantKernel.advance: the most substeps one call integrates (0 ≤ n ≤ MAX_SUBSTEPS)
constexpr int MAX_SUBSTEPS = 1000000;

// cartesian_step: the guidance flags | the controller flags << STEP_CONTROLLER_SHIFT
constexpr int STEP_CONTROLLER_SHIFT = 16;
constexpr int STEP_GUIDANCE_MASK = (1 << STEP_CONTROLLER_SHIFT) - 1;
static_assert(G_REDIRECT < (1 << STEP_CONTROLLER_SHIFT), "guidance flags overlap the controller's");

// every integer constant, by its exported name
const std::pair<const char *, int> INTEGERS[] = {
    {"PLACEMENT_SIZE", PLACEMENT_SIZE}, {"INERTIA_SIZE", INERTIA_SIZE},
    {"A_NONFINITE", A_NONFINITE}, {"A_SATURATED", A_SATURATED},
    {"ROW_E", ROW_E}, {"ROW_DE", ROW_DE}, {"ROW_R", ROW_R}, {"ROW_TAU", ROW_TAU}, {"ROW_DEMAND", ROW_DEMAND},
    {"ROW_SATURATED", ROW_SATURATED}, {"ROW_INERTIA", ROW_INERTIA}, {"ROW_CORIOLIS", ROW_CORIOLIS},
    {"ROW_GRAVITY", ROW_GRAVITY}, {"ROW_FRICTION", ROW_FRICTION}, {"ROW_FEEDBACK", ROW_FEEDBACK},
    {"ROW_NN", ROW_NN}, {"ROWS_PLAIN", ROWS_PLAIN}, {"ROWS_SUBNETS", ROWS_SUBNETS},
    {"ROWS_SUBNETS_NN", ROWS_SUBNETS_NN},
    {"G_NEAR_SINGULAR", G_NEAR_SINGULAR}, {"G_JOINT_LIMIT", G_JOINT_LIMIT}, {"G_STATUS_MASK", G_STATUS_MASK},
    {"G_NONFINITE", G_NONFINITE}, {"G_REDIRECT", G_REDIRECT},
    {"X_E", X_E}, {"X_DQ", X_DQ}, {"X_DDQ", X_DDQ}, {"X_LIMITED", X_LIMITED}, {"X_COLS", X_COLS},
    {"INFO_SIGMA", INFO_SIGMA}, {"INFO_DAMPING", INFO_DAMPING}, {"INFO_MANIPULABILITY", INFO_MANIPULABILITY},
    {"INFO_RESIDUAL", INFO_RESIDUAL}, {"INFO_SIZE", INFO_SIZE},
    {"WEIGHTING_NONE", WEIGHTING_NONE}, {"WEIGHTING_MATRIX", WEIGHTING_MATRIX},
    {"WEIGHTING_ERROR_ONLY", WEIGHTING_ERROR_ONLY},
    {"LIMITS_OFF", LIMITS_OFF}, {"LIMITS_CLAMP", LIMITS_CLAMP}, {"LIMITS_REDIRECT", LIMITS_REDIRECT},
    {"P_NONFINITE", P_NONFINITE}, {"MAX_SUBSTEPS", MAX_SUBSTEPS},
    {"STEP_CONTROLLER_SHIFT", STEP_CONTROLLER_SHIFT}, {"STEP_GUIDANCE_MASK", STEP_GUIDANCE_MASK},
};

// the joint type codes by Pinocchio's joint short names
const std::pair<const char *, int> JOINT_TYPES[] = {
    {"JointModelRX", JOINT_RX}, {"JointModelRY", JOINT_RY}, {"JointModelRZ", JOINT_RZ},
    {"JointModelPX", JOINT_PX}, {"JointModelPY", JOINT_PY}, {"JointModelPZ", JOINT_PZ},
    {"JointModelRevoluteUnaligned", JOINT_REVOLUTE_UNALIGNED},
    {"JointModelPrismaticUnaligned", JOINT_PRISMATIC_UNALIGNED},
};
}  // namespace contract

using namespace contract;

// ---------------------------------------------------------------------------------------------
// Argument checks.  Every entry point below validates what it is handed with these before it
// reads or writes anything (the Python callers check first: these are the last line).  A size,
// shape, layout or scalar value: ValueError (std::invalid_argument); an index (parent joint,
// frame parent): IndexError (std::out_of_range); not an array, another dtype or byte order, an
// object that is not a constructed kernel: TypeError.  Each message names the argument and
// what was expected.
// ---------------------------------------------------------------------------------------------

[[noreturn]] void bad_value(const std::string &msg) { throw std::invalid_argument(msg); }
[[noreturn]] void bad_index(const std::string &msg) { throw std::out_of_range(msg); }

std::string str(double x) {
  std::ostringstream o;
  o.precision(17);
  o << x;
  return o.str();
}

void check_size(Eigen::Index got, Eigen::Index expected, const char *name) {
  if (got != expected)
    bad_value(std::string(name) + ": expected " + std::to_string(expected) + " values, got " + std::to_string(got));
}

// scalars: finite, finite and > 0, finite and ≥ 0
void check_finite(double x, const char *name) {
  if (!std::isfinite(x)) bad_value(std::string(name) + ": expected a finite number, got " + str(x));
}
void check_positive(double x, const char *name) {
  if (!(std::isfinite(x) && x > 0.0)) bad_value(std::string(name) + ": expected a finite number > 0, got " + str(x));
}
void check_non_negative(double x, const char *name) {
  if (!(std::isfinite(x) && x >= 0.0)) bad_value(std::string(name) + ": expected a finite number >= 0, got " + str(x));
}

std::string shape_str(Eigen::Index rows, Eigen::Index cols) {  // cols < 0: a vector
  return cols < 0 ? "(" + std::to_string(rows) + ",)" : "(" + std::to_string(rows) + ", " + std::to_string(cols) + ")";
}

// ---------------------------------------------------------------------------------------------
// The model spec: a Pinocchio model from its description, as control.core.fastpath.model_spec
// writes it: per joint (in order 1..njoints−1) its parent, type code (contract::JOINT_*), axis,
// placement in the parent joint [R | t] (PLACEMENT_SIZE values) and inertia as Pinocchio's
// INERTIA_SIZE dynamic parameters; the armature, the gravity [m/s²] and one frame (parent joint,
// placement).  Every multibody algorithm below then runs on the same numbers as the Python model.
// Checked: at least one joint, every array's shape against the joint count, each parent index
// below its joint's own index (a tree in Pinocchio's order), each type code known (every type is
// one degree of freedom: nq = nv = the joint count), the frame's parent joint in range.
// ---------------------------------------------------------------------------------------------

struct Built {
  Model model;
  pinocchio::FrameIndex frame;
};

pinocchio::SE3 placement(const RowMat &P, Eigen::Index i) {
  Eigen::Matrix3d R;
  R << P(i, 0), P(i, 1), P(i, 2), P(i, 3), P(i, 4), P(i, 5), P(i, 6), P(i, 7), P(i, 8);
  return pinocchio::SE3(R, Eigen::Vector3d(P(i, 9), P(i, 10), P(i, 11)));
}

void check_spec_shape(const char *name, Eigen::Index rows, Eigen::Index cols, Eigen::Index want_rows,
                      Eigen::Index want_cols) {
  if (rows != want_rows || cols != want_cols)
    bad_value(std::string("model spec: ") + name + ": expected shape " + shape_str(want_rows, want_cols) +
              ", got " + shape_str(rows, cols));
}

Built build_model(const std::vector<int> &parents, const std::vector<int> &types, const RowMat &axes,
                  const RowMat &placements, const RowMat &inertias, const VectorXd &armature,
                  const VectorXd &gravity, int frame_parent, const RowMat &frame_placement) {
  const auto nj = static_cast<Eigen::Index>(parents.size());
  if (nj < 1) bad_value("model spec: parents: expected at least one joint, got none");
  check_spec_shape("types", static_cast<Eigen::Index>(types.size()), -1, nj, -1);
  check_spec_shape("axes", axes.rows(), axes.cols(), nj, 3);
  check_spec_shape("placements", placements.rows(), placements.cols(), nj, PLACEMENT_SIZE);
  check_spec_shape("inertias", inertias.rows(), inertias.cols(), nj, INERTIA_SIZE);
  check_spec_shape("armature", armature.size(), -1, nj, -1);
  check_spec_shape("gravity", gravity.size(), -1, 3, -1);
  check_spec_shape("frame placement", frame_placement.rows(), frame_placement.cols(), 1, PLACEMENT_SIZE);
  for (Eigen::Index i = 0; i < nj; ++i) {  // joint i + 1: its parent is a joint before it (0: the universe)
    if (parents[i] < 0 || parents[i] > i)
      bad_index("model spec: parents[" + std::to_string(i) + "] = " + std::to_string(parents[i]) +
                ": expected a parent joint index in [0, " + std::to_string(i) + "] (below joint " +
                std::to_string(i + 1) + "'s own index)");
    if (types[i] < JOINT_RX || types[i] > JOINT_PRISMATIC_UNALIGNED)
      bad_value("model spec: types[" + std::to_string(i) + "] = " + std::to_string(types[i]) +
                ": unknown joint type code (expected " + std::to_string(JOINT_RX) + ".." +
                std::to_string(JOINT_PRISMATIC_UNALIGNED) + ", contract::JOINT_TYPES)");
  }
  if (frame_parent < 0 || frame_parent > nj)
    bad_index("model spec: frame parent = " + std::to_string(frame_parent) + ": expected a joint index in [0, " +
              std::to_string(nj) + "]");
  Built b;
  Model &m = b.model;
  for (Eigen::Index i = 0; i < nj; ++i) {
    const auto parent = static_cast<pinocchio::JointIndex>(parents[i]);
    const Eigen::Vector3d axis = axes.row(i).transpose();
    const std::string name = "j" + std::to_string(i + 1);
    const pinocchio::SE3 M = placement(placements, i);
    pinocchio::JointModel jm;
    switch (types[i]) {
      case JOINT_RX: jm = pinocchio::JointModelRX(); break;
      case JOINT_RY: jm = pinocchio::JointModelRY(); break;
      case JOINT_RZ: jm = pinocchio::JointModelRZ(); break;
      case JOINT_PX: jm = pinocchio::JointModelPX(); break;
      case JOINT_PY: jm = pinocchio::JointModelPY(); break;
      case JOINT_PZ: jm = pinocchio::JointModelPZ(); break;
      case JOINT_REVOLUTE_UNALIGNED: jm = pinocchio::JointModelRevoluteUnaligned(axis); break;
      case JOINT_PRISMATIC_UNALIGNED: jm = pinocchio::JointModelPrismaticUnaligned(axis); break;
      default: bad_value("model spec: unknown joint type code " + std::to_string(types[i]));  // checked above
    }
    const auto id = m.addJoint(parent, jm, M, name);
    const pinocchio::Inertia::Vector10 pi = inertias.row(i).transpose();
    m.inertias[id] = pinocchio::Inertia::FromDynamicParameters(pi);
  }
  if (m.nv != nj || m.nq != nj) bad_value("model spec: one degree of freedom per joint expected");
  m.armature = armature;
  m.gravity.linear(Eigen::Vector3d(gravity));  // fixed size: Pinocchio 3 asserts it at compile time
  b.frame = m.addFrame(pinocchio::Frame("tool", static_cast<pinocchio::JointIndex>(frame_parent), 0,
                                        placement(frame_placement, 0), pinocchio::OP_FRAME));
  return b;
}

// the model spec as one Python tuple (parents, types, axes, placements, inertias, armature,
// gravity, frame parent, frame placement)
using Spec = std::tuple<std::vector<int>, std::vector<int>, RowMat, RowMat, RowMat, VectorXd, VectorXd, int, RowMat>;

Built build(const Spec &s) {
  return build_model(std::get<0>(s), std::get<1>(s), std::get<2>(s), std::get<3>(s), std::get<4>(s),
                     std::get<5>(s), std::get<6>(s), std::get<7>(s), std::get<8>(s));
}

using RefC = Eigen::Ref<const VectorXd>;  // the argument type of libpinocchio's instantiations

// ---------------------------------------------------------------------------------------------
// numpy arrays without conversion: the kernels take the loop's arrays as they come.  An input
// (read only) is any float64 array of native byte order and the expected shape, with any
// strides: its elements are copied into the kernel's own vectors one by one from data + i·stride,
// as numpy itself reads them (views, negative steps, unaligned buffers are read correctly).  An
// output (written in place) must also be writable, aligned and C-contiguous.  Anything else is
// refused before it is read or written: not an array, another dtype or byte order: TypeError;
// another shape, a read-only, unaligned or strided output: ValueError, naming the argument.
// ---------------------------------------------------------------------------------------------

using VMap = Eigen::Map<const VectorXd, 0, Eigen::InnerStride<>>;
using MVMap = Eigen::Map<VectorXd, 0, Eigen::InnerStride<>>;
using RowMat3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
using M3Map = Eigen::Map<const RowMat3, 0, Eigen::Stride<Eigen::Dynamic, Eigen::Dynamic>>;
namespace npy = py::detail;

std::string shape_str(const npy::PyArray_Proxy *a) {
  std::string out = "(";
  for (int k = 0; k < a->nd; ++k) out += (k ? ", " : "") + std::to_string(a->dimensions[k]);
  return out + (a->nd == 1 ? ",)" : ")");
}

// The expected shape, for the messages: (rows,) for cols < 0, else (rows, cols); `text` if given.
struct Want {
  Eigen::Index rows, cols;
  const char *text = nullptr;
  std::string str() const { return text ? std::string(text) : shape_str(rows, cols); }
};

// h as a float64 array (native byte order) of nd dimensions (the messages are built only on an error)
const npy::PyArray_Proxy *float64_array(py::handle h, int nd, const char *name, const Want &want) {
  const auto &api = npy::npy_api::get();
  if (!api.PyArray_Check_(h.ptr()))
    throw py::type_error(std::string(name) + ": expected a float64 numpy array of shape " + want.str() +
                         ", got " + Py_TYPE(h.ptr())->tp_name);
  const auto *a = npy::array_proxy(h.ptr());
  const auto *d = npy::array_descriptor_proxy(a->descr);
#if PY_BIG_ENDIAN
  constexpr char foreign = '<';
#else
  constexpr char foreign = '>';
#endif
  if (d->type_num != npy::npy_api::NPY_DOUBLE_ || d->byteorder == foreign)
    throw py::type_error(std::string(name) + ": expected a float64 array (native byte order) of shape " +
                         want.str() + ", got dtype " + std::string(py::str(py::handle(a->descr))));
  if (a->nd != nd) bad_value(std::string(name) + ": expected shape " + want.str() + ", got " + shape_str(a));
  return a;
}

// a checked input: its elements are read by copying them out (any strides, any alignment)
struct In {
  const char *data;
  Py_ssize_t s0, s1;  // strides [bytes]
  double at(Eigen::Index i, Eigen::Index j = 0) const {
    double x;
    std::memcpy(&x, data + i * s0 + j * s1, sizeof x);
    return x;
  }
  void into(VectorXd &v) const {  // v already has the checked size
    for (Eigen::Index i = 0; i < v.size(); ++i) v[i] = at(i);
  }
  template <class V3>
  void into3(V3 &v) const {
    for (Eigen::Index i = 0; i < 3; ++i) v[i] = at(i);
  }
  void into(RowMat3 &R) const {
    for (Eigen::Index i = 0; i < 3; ++i)
      for (Eigen::Index j = 0; j < 3; ++j) R(i, j) = at(i, j);
  }
};

In vec(py::handle h, Eigen::Index n, const char *name) {
  const Want want{n, -1};
  const auto *a = float64_array(h, 1, name, want);
  if (a->dimensions[0] != n)
    bad_value(std::string(name) + ": expected shape " + want.str() + ", got " + shape_str(a));
  return In{a->data, a->strides[0], 0};
}

In mat3(py::handle h, const char *name) {
  const Want want{3, 3};
  const auto *a = float64_array(h, 2, name, want);
  if (a->dimensions[0] != 3 || a->dimensions[1] != 3)
    bad_value(std::string(name) + ": expected shape " + want.str() + ", got " + shape_str(a));
  return In{a->data, a->strides[0], a->strides[1]};
}

// a checked output of shape (rows, cols) (cols < 0: a vector): writable, aligned, C-contiguous
double *out_data(py::handle h, Eigen::Index rows, Eigen::Index cols, const char *name) {
  const Want want{rows, cols};
  const auto *a = float64_array(h, cols < 0 ? 1 : 2, name, want);
  if (a->dimensions[0] != rows || (cols >= 0 && a->dimensions[1] != cols))
    bad_value(std::string(name) + ": expected shape " + want.str() + ", got " + shape_str(a));
  constexpr int need = npy::npy_api::NPY_ARRAY_WRITEABLE_ | npy::npy_api::NPY_ARRAY_ALIGNED_ |
                       npy::npy_api::NPY_ARRAY_C_CONTIGUOUS_;
  if ((a->flags & need) != need)
    bad_value(std::string(name) + ": expected a writable, aligned, C-contiguous float64 array of shape " + want.str() +
              " (it is written in place), got " +
              (!(a->flags & npy::npy_api::NPY_ARRAY_WRITEABLE_) ? "a read-only array"
               : !(a->flags & npy::npy_api::NPY_ARRAY_ALIGNED_) ? "an unaligned array"
                                                                 : "a non-contiguous array"));
  return reinterpret_cast<double *>(a->data);
}

MVMap out_vec(py::handle h, Eigen::Index n, const char *name) {
  return MVMap(out_data(h, n, -1, name), n, Eigen::InnerStride<>(1));
}

Eigen::Map<RowMat> out_rows(py::handle h, Eigen::Index rows, Eigen::Index cols, const char *name) {
  return Eigen::Map<RowMat>(out_data(h, rows, cols, name), rows, cols);
}

// ---------------------------------------------------------------------------------------------
// Calls on an object that is not a constructed kernel.  `Kernel.__new__(Kernel)` makes a Python
// object whose C++ value was never constructed (pybind11 would hand methods raw storage), and an
// unbound method can be called on any object: every method takes `self` as a handle and reaches
// the kernel through constructed<T>, which refuses both with a TypeError.
// ---------------------------------------------------------------------------------------------

template <class T>
T &constructed(py::handle self, const char *cls) {
  static const auto *const ti = npy::get_type_info(typeid(T));  // (registered when the module loaded)
  if (ti == nullptr || !PyObject_TypeCheck(self.ptr(), ti->type))
    throw py::type_error(std::string(cls) + ": expected a " + cls + " instance, got " + Py_TYPE(self.ptr())->tp_name);
  auto *inst = reinterpret_cast<npy::instance *>(self.ptr());
  auto vh = inst->get_value_and_holder(ti, false);
  if (!vh || !vh.holder_constructed() || vh.value_ptr() == nullptr)
    throw py::type_error(std::string(cls) + ": this object was never constructed (created by __new__ without "
                         "__init__)");
  return *vh.value_ptr<T>();
}

// ---------------------------------------------------------------------------------------------
// The Slotine–Li regressor in one backward pass
//
// Pinocchio's joint torque regressor Y(q, v, a) (= M a + C(v) v + g, Christoffel C) is, per
// body i, the body regressor B(v_i, a_i − g_i) projected onto the joints that carry body i.  The
// projection is linear in B, so the polarised Slotine–Li combination of dynamics.slotine_li_regressor,
// Y = 2 Y(q, (q̇ + q̇_r)/√8, q̈_r) − Y(q, (q̇ − q̇_r)/2, q̈_r), needs two forward passes (cheap, per
// joint) but only one backward projection (O(n²) 6 × 10 actions: most of a regressor's cost) of
// B_i = 2 B(v1_i, a1_i) − B(v2_i, a2_i).  The subnet torques of thesis eqs. (61)–(63) then follow
// from body wrenches B_part,i π_i and an RNEA-like backward pass of 6-vectors.  Checked against
// pinocchio.computeJointTorqueRegressor in tests/test_fastpath.py.
// ---------------------------------------------------------------------------------------------

using Body = Eigen::Matrix<double, 6, 10>;
using Vec6 = Eigen::Matrix<double, 6, 1>;

class SlotineLi {
 public:
  explicit SlotineLi(const Model &m) : n_(m.nv), nb_(m.njoints - 1) {
    S_.resize(nb_);
    idx_.resize(nb_);
    B_.resize(nb_);
    V_.resize(nb_);
    A_.resize(nb_);
    BG_.resize(nb_);
    BM_.resize(nb_);
    vb_.setZero(n_);
    z_.setZero(n_);
    for (Eigen::Index i = 0; i < nb_; ++i) {
      const auto j = static_cast<pinocchio::JointIndex>(i + 1);
      if (m.joints[j].nv() != 1) throw py::value_error("the kernels need one degree of freedom per joint");
      idx_[i] = m.joints[j].idx_v();
      // the motion subspace of a 1-DoF joint is one constant 6-vector in its frame [v; ω]
      pinocchio::Data d(m);
      VectorXd q = pinocchio::neutral(m), v = VectorXd::Zero(m.nv);
      v[idx_[i]] = 1.0;
      pinocchio::forwardKinematics(m, d, RefC(q), RefC(v));
      Vec6 s = d.v[j].toVector();
      if (m.parents[j] > 0) s -= d.liMi[j].actInv(d.v[m.parents[j]]).toVector();
      S_[i] = s;
    }
  }

  // Y (n × 10 nb) with Y π = M(q) q̈_r + C(q, q̇) q̇_r + g(q); data.liMi left at q.
  // With `parts`, also the body regressors of the gravity and inertia subnets (BG_, BM_).
  void regressor(const Model &m, Data &d, const VectorXd &q, const VectorXd &dq, const VectorXd &dqr,
                 const VectorXd &ddqr, MatrixXd &Y, bool parts) {
    pinocchio::forwardKinematics(m, d, RefC(q));  // the placements liMi, once
    vb_ = (dq + dqr) * (1.0 / std::sqrt(8.0));
    motions(m, d, vb_, ddqr);
    for (Eigen::Index i = 0; i < nb_; ++i) pinocchio::bodyRegressor(V_[i], A_[i], B_[i]);
    for (Eigen::Index i = 0; i < nb_; ++i) B_[i] *= 2.0;
    vb_ = (dq - dqr) * 0.5;
    motions(m, d, vb_, ddqr);
    for (Eigen::Index i = 0; i < nb_; ++i) {
      pinocchio::bodyRegressor(V_[i], A_[i], F_);
      B_[i] -= F_;
    }
    if (parts) {  // q̇ = 0: Y(q, 0, q̈_r) = Y_M + Y_G, Y(q, 0, 0) = Y_G
      motions(m, d, z_, ddqr);
      for (Eigen::Index i = 0; i < nb_; ++i) pinocchio::bodyRegressor(V_[i], A_[i], BM_[i]);
      motions(m, d, z_, z_);
      for (Eigen::Index i = 0; i < nb_; ++i) {
        pinocchio::bodyRegressor(V_[i], A_[i], BG_[i]);
        BM_[i] -= BG_[i];
      }
    }
    project(m, d, Y);
  }

  // the torques of body wrenches f_i = B_i π_i (RNEA's backward pass): which = 0 gravity (BG),
  // 1 inertia (BM), 2 Coriolis (B − BM − BG)
  void part_torque(const Model &m, const Data &d, int which, const Eigen::Ref<const VectorXd> &pi,
                   Eigen::Ref<VectorXd> tau) {
    f_.resize(nb_);
    for (Eigen::Index i = 0; i < nb_; ++i) {
      const auto p = pi.segment<10>(10 * i);
      if (which == 0)
        f_[i] = BG_[i] * p;
      else if (which == 1)
        f_[i] = BM_[i] * p;
      else
        f_[i] = (B_[i] - BM_[i] - BG_[i]) * p;
    }
    for (Eigen::Index i = nb_ - 1; i >= 0; --i) {
      const auto j = static_cast<pinocchio::JointIndex>(i + 1);
      tau[idx_[i]] = S_[i].dot(f_[i]);
      if (m.parents[j] > 0) {
        const pinocchio::SE3 &M = d.liMi[j];
        const Eigen::Vector3d fl = M.rotation() * f_[i].head<3>();
        f_[m.parents[j] - 1].head<3>() += fl;
        f_[m.parents[j] - 1].tail<3>() += M.rotation() * f_[i].tail<3>() + M.translation().cross(fl);
      }
    }
  }

 private:
  // body velocities V_i and accelerations A_i (gravity included: A_0 = −g, as in Pinocchio's
  // regressor) for joint velocities v and accelerations a, on the placements liMi of d:
  // V_i = X_i←p V_p + S_i v_i, A_i = X_i←p A_p + S_i a_i + V_i × S_i v_i (1-DoF joints: c_i = 0;
  // pinocchio::forwardKinematics's second step, without recomputing the placements)
  void motions(const Model &m, const Data &d, const VectorXd &v, const VectorXd &a) {
    const pinocchio::Motion g0(-m.gravity.linear(), Eigen::Vector3d::Zero());
    for (Eigen::Index i = 0; i < nb_; ++i) {
      const auto j = static_cast<pinocchio::JointIndex>(i + 1);
      const auto p = m.parents[j];
      const pinocchio::Motion vj(S_[i] * v[idx_[i]]);
      if (p > 0) {
        V_[i] = d.liMi[j].actInv(V_[p - 1]) + vj;
        A_[i] = d.liMi[j].actInv(A_[p - 1]);
      } else {
        V_[i] = vj;
        A_[i] = d.liMi[j].actInv(g0);
      }
      A_[i] += pinocchio::Motion(S_[i] * a[idx_[i]]) + (V_[i] ^ vj);
    }
  }

  // Y[:, 10 i : 10 i + 10] rows of the joints carrying body i: S_jᵀ (X_j←i B_i)
  void project(const Model &m, const Data &d, MatrixXd &Y) {
    Y.setZero(n_, 10 * nb_);
    for (Eigen::Index i = 0; i < nb_; ++i) {
      F_ = B_[i];
      for (auto j = static_cast<pinocchio::JointIndex>(i + 1); j > 0; j = m.parents[j]) {
        const Eigen::Index k = static_cast<Eigen::Index>(j) - 1;
        Y.block<1, 10>(idx_[k], 10 * i).noalias() = S_[k].transpose() * F_;
        if (m.parents[j] > 0) {
          const pinocchio::SE3 &M = d.liMi[j];
          Fl_.noalias() = M.rotation() * F_.topRows<3>();
          Fa_.noalias() = M.rotation() * F_.bottomRows<3>();
          Fa_.noalias() += pinocchio::skew(M.translation()) * Fl_;
          F_.topRows<3>() = Fl_;
          F_.bottomRows<3>() = Fa_;
        }
      }
    }
  }

  Eigen::Index n_, nb_;
  std::vector<Vec6> S_;
  std::vector<Eigen::Index> idx_;
  std::vector<Body> B_, BG_, BM_;
  std::vector<pinocchio::Motion> V_, A_;
  std::vector<Vec6> f_;
  Body F_;
  Eigen::Matrix<double, 3, 10> Fl_, Fa_;
  VectorXd vb_, z_;
};

// ---------------------------------------------------------------------------------------------
// Adaptive torque control (control/core/adaptive.py: AdaptiveController.torque and its update).
// Checked: both model specs, the gain model's joint count against the model's, λ, k_v, κ
// finite, the Coulomb width finite > 0, Γ, the box and the effort limits of their sizes; each
// step: the five joint vectors (nv,), dt finite > 0, the weights (writable (nw,)), `out`
// (writable (rows, nv)) and the learned subnet's W, V (still of their shapes and layout).
// ---------------------------------------------------------------------------------------------

class AdaptiveKernel {
 public:
  AdaptiveKernel(const Spec &model, const Spec &gain_model, bool shared, bool record, double lam, double kv,
                 double width, double kappa, bool adapt, bool project, bool saturate, const VectorXd &gamma,
                 const VectorXd &lo, const VectorXd &hi, const VectorXd &limit)
      : model_(build(model).model), gain_model_(build(gain_model).model), data_(model_),
        gain_data_(gain_model_), sl_(model_), n_(model_.nv), p_(10 * (model_.njoints - 1)), shared_(shared),
        record_(record), lam_(lam), kv_(kv), width_(width), kappa_(kappa), adapt_(adapt),
        project_(project), saturate_(saturate), gamma_(gamma), lo_(lo), hi_(hi), limit_(limit) {
    if (gain_model_.nv != n_)
      bad_value("gain model: expected " + std::to_string(n_) + " joints (the model's), got " +
                std::to_string(gain_model_.nv));
    check_finite(lam_, "lam");
    check_finite(kv_, "kv");
    check_positive(width_, "width");
    check_finite(kappa_, "kappa");
    nw_ = (shared_ ? p_ : 3 * p_) + 2 * n_;
    check_size(gamma_.size(), nw_, "gamma");
    check_size(lo_.size(), nw_, "lo");
    check_size(hi_.size(), nw_, "hi");
    check_size(limit_.size(), n_, "limit");
    Y_.setZero(n_, p_);
    YM_ = YC_ = YG_ = Y_;
    Kv_.setZero(n_, n_);
    for (VectorXd *v : {&q_, &dq_, &qd_, &dqd_, &ddqd_, &e_, &de_, &r_, &dqr_, &ddqr_, &sgn_, &tm_, &tf_, &tfb_,
                        &dem_, &tau_, &ru_, &vb_, &z_, &sat_, &part_})
      v->setZero(n_);
    grad_.setZero(nw_);
    buf_.setZero(nw_);
    dtg_ = gamma_;
  }

  int rows() const { return record_ ? (nn_ ? ROWS_SUBNETS_NN : ROWS_SUBNETS) : ROWS_PLAIN; }

  // K_v = k M̂(q) + diag(kd): the damping part of the feedback (control/core/arm_gains.py), (nv,) finite >= 0
  void set_damping_gain(const VectorXd &kd) {
    check_size(kd.size(), n_, "damping gain");
    if (!kd.allFinite() || (kd.array() < 0.0).any()) bad_value("damping gain: expected finite values >= 0");
    kd_ = kd;
  }

  // The learned residual subnet (control/core/adaptive.py: the forward pass and the weight
  // update of AdaptiveController's network): f̂ = Ŵᵀσ(V̂ᵀx̄), the Lewis–Yeşildirek–Liu laws.  W (L+1, n) and V (5n+1, L) are
  // the controller's C-contiguous float64 arrays, updated in place (references kept here, their
  // shapes and layout checked again at every step: the arrays are the caller's).
  void set_nn(double gain_w, double gain_v, double kappa, const VectorXd &out_scale, const VectorXd &center,
              const VectorXd &inv_scale, const VectorXd &w_bound, double v_bound, bool squash, py::handle W,
              py::handle V) {
    const Eigen::Index ni = 5 * n_;
    check_size(out_scale.size(), n_, "out_scale");
    check_size(center.size(), ni, "center");
    check_size(inv_scale.size(), ni, "inv_scale");
    if (w_bound.size() != 0) check_size(w_bound.size(), n_, "w_bound (or empty: no bound)");
    const std::string want_v = "(" + std::to_string(ni + 1) + ", L) with L >= 1";
    const auto *av = float64_array(V, 2, "V", Want{ni + 1, 0, want_v.c_str()});
    const Eigen::Index L = av->dimensions[1];
    if (av->dimensions[0] != ni + 1 || L < 1) bad_value("V: expected shape " + want_v + ", got " + shape_str(av));
    double *Vp = out_data(V, ni + 1, L, "V");
    double *Wp = out_data(W, L + 1, n_, "W");
    nn_ = true;
    L_ = L;
    Wref_ = py::reinterpret_borrow<py::object>(W);
    Vref_ = py::reinterpret_borrow<py::object>(V);
    Wp_ = Wp;
    Vp_ = Vp;
    Fw_ = gain_w;
    Gv_ = gain_v;
    kn_ = kappa;
    S_ = out_scale;
    xc_ = center;
    xis_ = inv_scale;
    wb_ = w_bound;
    vb_nn_ = v_bound;
    squash_ = squash;
    xb_.setZero(ni + 1);
    xb_[0] = 1.0;
    zn_.setZero(L);
    sig_.setZero(L + 1);
    sig_[0] = 1.0;
    sp_.setZero(L);
    an_.setZero(L + 1);
    hv_.setZero(L);
    tnn_.setZero(n_);
    dW_.setZero(L + 1, n_);
    dV_.setZero(ni + 1, L);
  }

  // One control period (Python: AdaptiveController.torque): reads q, q̇, q_d, q̇_d, q̈_d, writes
  // e, ė, r, τ, demand, saturated (and the subnet torques) into the rows of `out`, updates the
  // weights `w` in place; returns A_NONFINITE | A_SATURATED flags (rows: contract::ROW_*).
  int step(py::handle q, py::handle dq, py::handle q_d, py::handle dq_d, py::handle ddq_d, double dt,
           py::handle w, py::handle out) {
    const In iq = vec(q, n_, "q"), idq = vec(dq, n_, "dq"), iqd = vec(q_d, n_, "q_d"), idqd = vec(dq_d, n_, "dq_d"),
             iddqd = vec(ddq_d, n_, "ddq_d");
    Outputs o = outputs(dt, w, out);
    iq.into(q_);
    idq.into(dq_);
    iqd.into(qd_);
    idqd.into(dqd_);
    iddqd.into(ddqd_);
    return compute(dt, o.w, o.out);
  }

  // The checked outputs of a step: dt finite > 0, the weights (nw,) and `out` (rows, nv), both
  // writable, aligned and C-contiguous, and the learned subnet's arrays W, V still of their
  // shapes and layout (the caller owns them: checked at every step, their pointers refreshed).
  struct Outputs {
    MVMap w;
    Eigen::Map<RowMat> out;
  };
  Outputs outputs(double dt, py::handle w, py::handle out) {
    check_positive(dt, "dt");
    Outputs o{out_vec(w, nw_, "weights"), out_rows(out, rows(), n_, "out")};
    if (nn_) {
      Vp_ = out_data(Vref_, 5 * n_ + 1, L_, "V (the learned subnet's, given to set_nn)");
      Wp_ = out_data(Wref_, L_ + 1, n_, "W (the learned subnet's, given to set_nn)");
    }
    return o;
  }

  // the same from vectors already in the kernel (the Cartesian step: q_d = q + e_θ from
  // guidance), with outputs checked by outputs()
  int step_from(const VectorXd &q, const VectorXd &dq, const VectorXd &q_d, const VectorXd &dq_d,
                const VectorXd &ddq_d, double dt, MVMap &W, Eigen::Map<RowMat> &O) {
    q_ = q;
    dq_ = dq;
    qd_ = q_d;
    dqd_ = dq_d;
    ddqd_ = ddq_d;
    return compute(dt, W, O);
  }

  Eigen::Index nv() const { return n_; }
  Eigen::Index nw() const { return nw_; }

 private:
  int compute(double dt, MVMap &w, Eigen::Map<RowMat> &out) {
    // a non-finite input does not always reach the torque: refuse it before anything is computed
    if (!(q_.allFinite() && dq_.allFinite() && qd_.allFinite() && dqd_.allFinite() && ddqd_.allFinite()))
      return A_NONFINITE;
    // K_v = k M̂(q) from the controller's gain model (crba fills the upper triangle)
    pinocchio::crba(gain_model_, gain_data_, RefC(q_));
    Kv_.triangularView<Eigen::Upper>() = gain_data_.M.triangularView<Eigen::Upper>();
    Kv_.triangularView<Eigen::StrictlyLower>() = gain_data_.M.transpose().triangularView<Eigen::StrictlyLower>();
    Kv_ *= kv_;
    if (kd_.size()) Kv_.diagonal() += kd_;
    // thesis eq. (43): e, ė, r = Λe + ė, q̇_r = q̇_d + Λe, q̈_r = q̈_d + Λė
    e_ = qd_ - q_;
    de_ = dqd_ - dq_;
    r_ = lam_ * e_ + de_;
    dqr_ = dqd_ + lam_ * e_;
    ddqr_ = lam_ * de_ + ddqd_;
    sgn_ = (dqd_ / width_).array().tanh();
    const auto wp = w.head(p_);
    const auto wf = w.tail(2 * n_);
    if (shared_) {  // one backward pass (SlotineLi), the subnet parts from body wrenches
      sl_.regressor(model_, data_, q_, dq_, dqr_, ddqr_, Y_, record_);
      tm_.noalias() = Y_ * wp;
    } else {  // three weight blocks: the three part regressors (dynamics.slotine_li_regressor_parts)
      slotine_li_parts();
      tm_.noalias() = YM_ * wp;
      tm_.noalias() += YC_ * w.segment(p_, p_);
      tm_.noalias() += YG_ * w.segment(2 * p_, p_);
    }
    // friction subnet Y_F θ̂_F on the desired velocity (thesis eq. 41), feedback K_v r
    tf_ = (dqd_.array() * wf.head(n_).array() + sgn_.array() * wf.tail(n_).array()).matrix();
    tfb_.noalias() = Kv_ * r_;
    dem_ = tm_ + tf_ + tfb_;  // thesis eq. (49)
    if (nn_) {  // the learned residual subnet, parallel to the regressor subnets
      nn_forward();
      dem_ += tnn_;
    }
    out.row(ROW_E) = e_.transpose();
    out.row(ROW_DE) = de_.transpose();
    out.row(ROW_R) = r_.transpose();
    out.row(ROW_DEMAND) = dem_.transpose();
    if (!dem_.allFinite()) return A_NONFINITE;  // nothing updated: the caller raises
    int flags = 0;
    bool any_sat = false;
    for (Eigen::Index i = 0; i < n_; ++i) {
      const bool s = std::abs(dem_[i]) > limit_[i];
      any_sat = any_sat || s;
      sat_[i] = s ? 1.0 : 0.0;
      tau_[i] = (s && saturate_) ? std::min(std::max(dem_[i], -limit_[i]), limit_[i]) : dem_[i];
    }
    if (any_sat) flags |= A_SATURATED;
    out.row(ROW_TAU) = tau_.transpose();
    out.row(ROW_SATURATED) = sat_.transpose();
    if (record_) {
      if (shared_) {
        for (int which = 0; which < 3; ++which) {
          sl_.part_torque(model_, data_, which, wp, part_);
          out.row(which == 0 ? ROW_GRAVITY : (which == 1 ? ROW_INERTIA : ROW_CORIOLIS)) = part_.transpose();
        }
      } else {
        out.row(ROW_INERTIA).noalias() = (YM_ * wp).transpose();
        out.row(ROW_CORIOLIS).noalias() = (YC_ * w.segment(p_, p_)).transpose();
        out.row(ROW_GRAVITY).noalias() = (YG_ * w.segment(2 * p_, p_)).transpose();
      }
      out.row(ROW_FRICTION) = tf_.transpose();
      out.row(ROW_FEEDBACK) = tfb_.transpose();
      if (nn_) out.row(ROW_NN) = tnn_.transpose();
    }
    if (adapt_) {
      update(w, dt, any_sat);
      if (nn_) nn_update(dt);
    }
    return flags;
  }

  using WMap = Eigen::Map<RowMat>;

  // x̄ = [1; (x − c) ⊙ s⁻¹] (velocities through tanh with nn_squash), x = [q, q̇, q_d, q̇_d, q̈_d]; z = V̂ᵀx̄; σ = [1; 1/(1 + e^−z)]; f̂ = Ŵᵀσ
  void nn_forward() {
    const Eigen::Index n = n_;
    xb_.segment(1, n) = q_;
    xb_.segment(1 + n, n) = dq_;
    xb_.segment(1 + 2 * n, n) = qd_;
    xb_.segment(1 + 3 * n, n) = dqd_;
    xb_.segment(1 + 4 * n, n) = ddqd_;
    xb_.tail(5 * n) -= xc_;
    xb_.tail(5 * n).array() *= xis_.array();
    if (squash_) {  // the velocity inputs as tanh(q̇ / s_v), tanh(q̇_d / s_v)
      xb_.segment(1 + n, n) = xb_.segment(1 + n, n).array().tanh().matrix();
      xb_.segment(1 + 3 * n, n) = xb_.segment(1 + 3 * n, n).array().tanh().matrix();
    }
    WMap W(Wp_, L_ + 1, n_), V(Vp_, 5 * n_ + 1, L_);
    zn_.noalias() = V.transpose() * xb_;
    for (Eigen::Index i = 0; i < L_; ++i) sig_[i + 1] = 1.0 / (1.0 + std::exp(-zn_[i]));
    tnn_.noalias() = W.transpose() * sig_;
  }

  // Ŵ += dt F [(σ̂ − σ̂′V̂ᵀx̄) rᵀ − κ‖r‖Ŵ] S,  V̂ += dt G [x̄ (σ̂′ᵀŴ r)ᵀ − κ‖r‖V̂] (both from the
  // weights before the step), then the ball projections; r without the saturated joints (ru_)
  void nn_update(double dt) {
    WMap W(Wp_, L_ + 1, n_), V(Vp_, 5 * n_ + 1, L_);
    sp_ = (sig_.tail(L_).array() * (1.0 - sig_.tail(L_).array())).matrix();
    const double nr = std::sqrt(ru_.dot(ru_));
    an_ = sig_;
    an_.tail(L_).array() -= sp_.array() * zn_.array();
    dW_.noalias() = an_ * ru_.transpose();
    dW_ -= (kn_ * nr) * W;
    const VectorXd col = (dt * Fw_) * S_;
    for (Eigen::Index j = 0; j < n_; ++j) dW_.col(j) *= col[j];
    hv_.noalias() = W.bottomRows(L_) * ru_;
    hv_.array() *= sp_.array();
    dV_.noalias() = xb_ * hv_.transpose();
    dV_ -= (kn_ * nr) * V;
    dV_ *= dt * Gv_;
    W += dW_;
    V += dV_;
    if (wb_.size()) {
      for (Eigen::Index j = 0; j < n_; ++j) {
        const double nj = W.col(j).norm();
        if (nj > wb_[j]) W.col(j) *= wb_[j] / nj;
      }
    }
    if (vb_nn_ > 0.0) {
      const double nv = V.norm();
      if (nv > vb_nn_) V *= vb_nn_ / nv;
    }
  }

  // Ŵ ← Ŵ + T Γ (φ rᵀ − κ‖r‖Ŵ), then the box projection (thesis eq. 57, App. B); the joints
  // that saturated are left out of r (no wind-up)
  void update(MVMap &w, double dt, bool any_sat) {
    for (Eigen::Index i = 0; i < n_; ++i) ru_[i] = (any_sat && sat_[i] != 0.0) ? 0.0 : r_[i];
    if (shared_) {
      grad_.head(p_).noalias() = Y_.transpose() * ru_;
    } else {
      grad_.head(p_).noalias() = YM_.transpose() * ru_;
      grad_.segment(p_, p_).noalias() = YC_.transpose() * ru_;
      grad_.segment(2 * p_, p_).noalias() = YG_.transpose() * ru_;
    }
    grad_.segment(nw_ - 2 * n_, n_) = dqd_.cwiseProduct(ru_);
    grad_.tail(n_) = sgn_.cwiseProduct(ru_);
    if (dt != dt_last_) {
      dtg_ = dt * gamma_;
      dt_last_ = dt;
    }
    buf_ = grad_ - (kappa_ * std::sqrt(ru_.dot(ru_))) * w;
    w += buf_.cwiseProduct(dtg_);
    if (project_) w = w.cwiseMax(lo_).cwiseMin(hi_);
  }

  // Y_G = Y(q, 0, 0), Y_M = Y(q, 0, q̈_r) − Y_G, Y_C by polarisation (dynamics.slotine_li_regressor_parts)
  void slotine_li_parts() {
    YG_ = pinocchio::computeJointTorqueRegressor(model_, data_, q_, z_, z_);
    YM_ = pinocchio::computeJointTorqueRegressor(model_, data_, q_, z_, ddqr_);
    YM_ -= YG_;
    vb_ = (dq_ + dqr_) * 0.5;
    YC_ = pinocchio::computeJointTorqueRegressor(model_, data_, q_, vb_, z_);
    vb_ = (dq_ - dqr_) * 0.5;
    YC_ -= pinocchio::computeJointTorqueRegressor(model_, data_, q_, vb_, z_);
  }

  Model model_, gain_model_;
  Data data_, gain_data_;
  SlotineLi sl_;
  Eigen::Index n_, p_, nw_ = 0;
  bool shared_, record_;
  double lam_, kv_, width_, kappa_;
  bool adapt_, project_, saturate_;
  VectorXd gamma_, lo_, hi_, limit_;
  MatrixXd Y_, YM_, YC_, YG_, Kv_;
  VectorXd kd_;  // diag of the damping part of K_v (empty: none)
  VectorXd q_, dq_, qd_, dqd_, ddqd_, e_, de_, r_, dqr_, ddqr_, sgn_, tm_, tf_, tfb_, dem_, tau_, ru_, vb_, z_, sat_, part_;
  VectorXd grad_, buf_, dtg_;
  double dt_last_ = std::nan("");
  // the learned residual subnet (set_nn)
  bool nn_ = false, squash_ = false;
  Eigen::Index L_ = 0;
  py::object Wref_, Vref_;
  double *Wp_ = nullptr, *Vp_ = nullptr;
  double Fw_ = 0.0, Gv_ = 0.0, kn_ = 0.0, vb_nn_ = 0.0;
  VectorXd S_, xc_, xis_, wb_, xb_, zn_, sig_, sp_, an_, hv_, tnn_;
  RowMat dW_, dV_;
};

// ---------------------------------------------------------------------------------------------
// Jacobian guidance (control/core/guidance.py: JacobianGuidance.update, "log" orientation error,
// every model joint solved).  Checked: the model spec (its frame: the tool), the weighting and
// limit-mode codes, W (k × 6, k ≥ 1) or K (6) for the weighting that uses it, ε, λ_max and the
// reach tolerance finite > 0, the horizon finite ≥ 0, the limit band (nv) each; each update: q,
// q̇ (nv,), the sample p, v, ω, a, ω̇ (3,) and R (3, 3), and the outputs X (writable (nv, X_COLS)),
// e_x (writable (6,)), info (writable (INFO_SIZE,)).
// ---------------------------------------------------------------------------------------------

class GuidanceKernel {
 public:
  // weighting: WEIGHTING_NONE, WEIGHTING_MATRIX (W, k × 6, on J and the right-hand sides) or
  // WEIGHTING_ERROR_ONLY (K, 6, on the pose error only); limit_mode: LIMITS_OFF, _CLAMP, _REDIRECT.
  GuidanceKernel(const Spec &model, int weighting, const RowMat &W, const VectorXd &K,
                 double epsilon, double lambda_max, int limit_mode, double horizon, const VectorXd &lo,
                 const VectorXd &hi, double reach_tolerance)
      : b_(build(model)), model_(b_.model), data_(b_.model), fid_(b_.frame), n_(b_.model.nv), weighting_(weighting),
        W_(W), K_(K), eps_(epsilon), lmax_(lambda_max), limit_mode_(limit_mode), h_(horizon), lo_(lo),
        hi_(hi), tol_(reach_tolerance) {
    check_size(lo_.size(), n_, "lo");
    check_size(hi_.size(), n_, "hi");
    if (weighting_ != WEIGHTING_NONE && weighting_ != WEIGHTING_MATRIX && weighting_ != WEIGHTING_ERROR_ONLY)
      bad_value("weighting: unknown code " + std::to_string(weighting_) + " (expected WEIGHTING_NONE, _MATRIX or "
                "_ERROR_ONLY)");
    if (limit_mode_ != LIMITS_OFF && limit_mode_ != LIMITS_CLAMP && limit_mode_ != LIMITS_REDIRECT)
      bad_value("limit_mode: unknown code " + std::to_string(limit_mode_) + " (expected LIMITS_OFF, _CLAMP or "
                "_REDIRECT)");
    check_positive(eps_, "epsilon");
    check_positive(lmax_, "lambda_max");
    check_non_negative(h_, "horizon");
    check_positive(tol_, "reach_tolerance");
    k_ = weighting_ == WEIGHTING_MATRIX ? W_.rows() : 6;
    if (weighting_ == WEIGHTING_MATRIX && (W_.rows() < 1 || W_.cols() != 6))
      bad_value("W: expected shape (k, 6) with k >= 1 task rows, got " + shape_str(W_.rows(), W_.cols()));
    if (weighting_ == WEIGHTING_ERROR_ONLY) check_size(K_.size(), 6, "K");
    tall_ = k_ > n_;
    const Eigen::Index g = tall_ ? n_ : k_;
    J6_.setZero(6, n_);
    Jw_.setZero(k_, n_);
    B_.setZero(6, 3);
    Bw_.setZero(k_, 3);
    G_.setZero(g, g);
    rhs_.setZero(g, 3);
    Ysol_.setZero(g, 3);
    X_.setZero(n_, 3);
    lim_.setZero(n_);
    es_ = Eigen::SelfAdjointEigenSolver<MatrixXd>(g);
    llt_ = Eigen::LLT<MatrixXd>(g);
    a0_.setZero(n_);
    q_.setZero(n_);
    dq_.setZero(n_);
    res_.setZero(k_);
  }

  // Writes X = [e_θ, q̇_d, q̈_d, limited] (n × X_COLS; limited: 1.0 for a joint clamped at its
  // limits, else 0.0), the task error e_x (6) and info = [σ_min, λ, √det G, residual]
  // (INFO_SIZE, indices INFO_*); returns the status bits | G_NONFINITE | G_REDIRECT (with either
  // of the last two, X is not written; with G_NONFINITE e_x and info are not meaningful either).
  // G_NONFINITE: the task error or rates, or a joint target or the residual, are not finite (no
  // non-finite number is ever returned in X).
  int update(py::handle q, py::handle dq, py::handle p_d, py::handle R_d, py::handle v_d, py::handle w_d,
             py::handle a_d, py::handle dw_d, py::handle X, py::handle e_x, py::handle info) {
    const In iq = vec(q, n_, "q"), idq = vec(dq, n_, "dq"), ip = vec(p_d, 3, "sample.p"), iR = mat3(R_d, "sample.R"),
             iv = vec(v_d, 3, "sample.v"), iw = vec(w_d, 3, "sample.w"), ia = vec(a_d, 3, "sample.a"),
             idw = vec(dw_d, 3, "sample.dw");
    auto Xo = out_rows(X, n_, X_COLS, "X");
    auto eo = out_vec(e_x, 6, "e_x");
    auto io = out_vec(info, INFO_SIZE, "info");
    iq.into(q_);
    idq.into(dq_);
    ip.into3(s_[0]);
    iv.into3(s_[1]);
    iw.into3(s_[2]);
    ia.into3(s_[3]);
    idw.into3(s_[4]);
    iR.into(Rd_);
    const auto v3 = [](const Eigen::Vector3d &x) { return VMap(x.data(), 3, Eigen::InnerStride<>(1)); };
    return compute(v3(s_[0]), M3Map(Rd_.data(), 3, 3, Eigen::Stride<Eigen::Dynamic, Eigen::Dynamic>(3, 1)),
                   v3(s_[1]), v3(s_[2]), v3(s_[3]), v3(s_[4]), Xo, eo, io);
  }

  Eigen::Index nv() const { return n_; }
  const VectorXd &q() const { return q_; }
  const VectorXd &dq() const { return dq_; }
  // [e_θ, q̇_d, q̈_d] (n × 3) of the last update (after the joint-limit clamping)
  const MatrixXd &x() const { return X_; }

  int compute(const VMap &p_d, const M3Map &R_d, const VMap &v_d, const VMap &w_d, const VMap &a_d,
              const VMap &dw_d, Eigen::Map<RowMat> &X, MVMap &e_x, MVMap &info) {
    const VectorXd &q = q_;
    pinocchio::forwardKinematics(model_, data_, RefC(q_), RefC(dq_), RefC(a0_));
    pinocchio::computeJointJacobians(model_, data_);
    pinocchio::updateFramePlacement(model_, data_, fid_);
    J6_.setZero();
    pinocchio::getFrameJacobian(model_, data_, fid_, pinocchio::LOCAL_WORLD_ALIGNED, J6_);
    const auto acc = pinocchio::getFrameClassicalAcceleration(model_, data_, fid_, pinocchio::LOCAL_WORLD_ALIGNED);
    const pinocchio::SE3 &oMf = data_.oMf[fid_];
    // rows [x_d − x; ẋ_d; ẍ_d − J̇q̇], e_R = log(R_d Rᵀ) (thesis eq. 10 on the relative rotation)
    const Eigen::Matrix3d Rrel = R_d * oMf.rotation().transpose();
    B_.col(0).head<3>() = p_d - oMf.translation();
    B_.col(0).tail<3>() = pinocchio::log3(Rrel);
    B_.col(1).head<3>() = v_d;
    B_.col(1).tail<3>() = w_d;
    B_.col(2).head<3>() = a_d - acc.linear();
    B_.col(2).tail<3>() = dw_d - acc.angular();
    if (!B_.allFinite()) return G_NONFINITE;
    e_x = B_.col(0);
    if (weighting_ == WEIGHTING_MATRIX) {
      Jw_.noalias() = W_ * J6_;
      Bw_.noalias() = W_ * B_;
    } else {
      Jw_ = J6_;
      Bw_ = B_;
      if (weighting_ == WEIGHTING_ERROR_ONLY) Bw_.col(0) = K_.cwiseProduct(B_.col(0));
    }
    solve(info);
    if (!X_.allFinite()) return G_NONFINITE;  // overflow in the solve: no non-finite target leaves
    int flags = info[INFO_DAMPING] > 0.0 ? G_NEAR_SINGULAR : 0;
    lim_.setZero();  // per joint: +1 predicted above its band, −1 below, 0 inside
    if (limit_mode_ != LIMITS_OFF) {
      bool any = false;
      for (Eigen::Index j = 0; j < n_; ++j) {
        const double x = q[j] + X_(j, 0) + X_(j, 1) * h_;
        if (x > hi_[j]) lim_[j] = 1.0;
        else if (x < lo_[j]) lim_[j] = -1.0;
        any = any || lim_[j] != 0.0;
      }
      if (any && limit_mode_ == LIMITS_REDIRECT) return flags | G_REDIRECT;
      for (Eigen::Index j = 0; j < n_; ++j) {
        const double s = lim_[j];
        if (s == 0.0) continue;
        X_(j, 0) = std::min(std::max(q[j] + X_(j, 0), lo_[j]), hi_[j]) - q[j];
        if (s * X_(j, 1) > 0.0) X_(j, 1) = 0.0;
        if (s * X_(j, 2) > 0.0) X_(j, 2) = 0.0;
      }
      if (any) flags |= G_JOINT_LIMIT;
    }
    // the task error the step cannot remove, |W(x_d − x) − WJ e_θ| (0 below the tolerance)
    double residual = 0.0;
    if (Bw_.col(0).squaredNorm() >= tol_ * tol_) {
      res_ = Bw_.col(0);
      res_.noalias() -= Jw_ * X_.col(0);
      residual = res_.norm();
      if (!std::isfinite(residual)) return G_NONFINITE;
    }
    info[INFO_RESIDUAL] = residual;
    X.col(X_E) = X_.col(0);
    X.col(X_DQ) = X_.col(1);
    X.col(X_DDQ) = X_.col(2);
    X.col(X_LIMITED) = lim_.cwiseAbs();
    return flags;
  }

 // the tool pose (4 × 4, reference frame) and the world-aligned tool Jacobian (6 × nv) of the
 // last update, for callers that log them (what the Python code leaves in its pinocchio.Data)
  RowMat last_pose() const {
    RowMat T = RowMat::Identity(4, 4);
    T.topLeftCorner<3, 3>() = data_.oMf[fid_].rotation();
    T.topRightCorner<3, 1>() = data_.oMf[fid_].translation();
    return T;
  }
  MatrixXd last_jacobian() const { return J6_; }

 private:
  // damped least squares X = J⁺ B, J⁺ = Jᵀ(JJᵀ + λ²I)⁻¹ or (JᵀJ + λ²I)⁻¹Jᵀ, λ² of
  // Maciejewski & Klein from σ_min (JacobianGuidance's damped least squares), into X_;
  // info[INFO_SIGMA, INFO_DAMPING, INFO_MANIPULABILITY] = σ_min, λ, √det G
  void solve(MVMap &info) {
    if (tall_)
      G_.noalias() = Jw_.transpose() * Jw_;
    else
      G_.noalias() = Jw_ * Jw_.transpose();
    es_.compute(G_, Eigen::EigenvaluesOnly);
    const VectorXd &ev = es_.eigenvalues();  // ascending
    const double sigma = ev[0] > 0.0 ? std::sqrt(ev[0]) : 0.0;
    double det = 1.0;
    for (Eigen::Index i = 0; i < ev.size(); ++i) det *= ev[i];
    const double manip = det > 0.0 ? std::sqrt(det) : 0.0;
    double lam2 = sigma >= eps_ ? 0.0 : lmax_ * lmax_ * (1.0 - (sigma / eps_) * (sigma / eps_));
    if (lam2 > 0.0) G_.diagonal().array() += lam2;
    if (tall_)
      rhs_.noalias() = Jw_.transpose() * Bw_;
    else
      rhs_ = Bw_;
    llt_.compute(G_);
    if (llt_.info() != Eigen::Success) {  // numerically singular despite the test (σ_min ~ rounding)
      lam2 += lmax_ * lmax_;
      G_.diagonal().array() += lmax_ * lmax_;
      llt_.compute(G_);
    }
    Ysol_ = llt_.solve(rhs_);
    if (tall_)
      X_ = Ysol_;
    else
      X_.noalias() = Jw_.transpose() * Ysol_;
    info[INFO_SIGMA] = sigma;
    info[INFO_DAMPING] = std::sqrt(lam2);
    info[INFO_MANIPULABILITY] = manip;
  }

  Built b_;
  Model &model_;
  Data data_;
  pinocchio::FrameIndex fid_;
  Eigen::Index n_, k_ = 6;
  int weighting_;
  RowMat W_;
  VectorXd K_;
  double eps_, lmax_;
  int limit_mode_;
  double h_;
  VectorXd lo_, hi_;
  double tol_;
  bool tall_ = false;
  pinocchio::Data::Matrix6x J6_;
  MatrixXd Jw_, B_, Bw_, G_, rhs_, Ysol_, X_;
  Eigen::SelfAdjointEigenSolver<MatrixXd> es_;
  Eigen::LLT<MatrixXd> llt_;
  VectorXd a0_, res_, q_, dq_, lim_;
  Eigen::Vector3d s_[5];  // the sample's p, v, ω, a, ω̇ of the update
  RowMat3 Rd_;            // and its R
};

// ---------------------------------------------------------------------------------------------
// Plant integration (control/sim/plants/pinocchio.py: PinocchioPlant's integrator, q ∈ ℝⁿ, no
// external wrenches), with the friction law of control/sim/plants/friction.py: the smoothed
// Coulomb (or Stribeck) level and its linearly-implicit treatment (FrictionLaw.implicit_terms).
// Checked: the model spec, the width finite > 0, max_newton ≥ 1; set_truth: the dynamic
// parameters (njoints − 1, INERTIA_SIZE), d, f and the armature (nv) each, before any is applied;
// set_stribeck: the ratio finite, v_s finite > 0; advance: q, q̇, q̈, τ (nv,), the outputs
// (writable (nv,) each), 0 ≤ n ≤ MAX_SUBSTEPS, h finite > 0.
// ---------------------------------------------------------------------------------------------

class PlantKernel {
 public:
  PlantKernel(const Spec &model, double width, int max_newton)
      : model_(build(model).model), data_(model_), n_(model_.nv), w_(check_width(width)), iw_(1.0 / width),
        max_newton_(max_newton) {
    if (model_.nq != model_.nv) bad_value("the plant kernel needs nq == nv");
    if (max_newton_ < 1) bad_value("max_newton: expected an integer >= 1, got " + std::to_string(max_newton_));
    for (VectorXd *v : {&qm_, &vm_, &v_, &a_, &vn_, &te_, &vk_, &t_, &s2_, &d_, &f_, &fw_, &arm0_, &q0_, &q1_,
                        &tau_})
      v->setZero(n_);
  }

  // the true dynamics changed (payload, friction scale): new inertias, d, f, nominal armature
  void set_truth(const RowMat &inertias, const CVec &damping, const CVec &friction, const CVec &armature) {
    if (inertias.rows() != model_.njoints - 1 || inertias.cols() != INERTIA_SIZE)
      bad_value("inertias: expected shape " + shape_str(model_.njoints - 1, INERTIA_SIZE) +
                " (the dynamic parameters of each body), got " + shape_str(inertias.rows(), inertias.cols()));
    check_size(damping.size(), n_, "damping");
    check_size(friction.size(), n_, "friction");
    check_size(armature.size(), n_, "armature");
    for (pinocchio::JointIndex j = 1; j < static_cast<pinocchio::JointIndex>(model_.njoints); ++j) {
      const pinocchio::Inertia::Vector10 pi = inertias.row(static_cast<Eigen::Index>(j) - 1).transpose();
      model_.inertias[j] = pinocchio::Inertia::FromDynamicParameters(pi);
    }
    d_ = damping;
    f_ = friction;
    arm0_ = armature;
    fw_ = f_ / w_;
    mode_ = (f_.array() > 0.0).any() ? 2 : ((d_.array() > 0.0).any() ? 1 : 0);
    h_coef_ = -1.0;
    model_.armature = arm0_;
  }

  // the Stribeck law (PinocchioPlant(friction="stribeck")): Coulomb level
  // g(q̇) = f + (ratio·f − f) exp(−(q̇/v_s)²), evaluated at each substep's start velocity
  void set_stribeck(double ratio, double vs) {
    check_finite(ratio, "ratio");
    check_positive(vs, "vs");
    stribeck_ = true;
    ratio_ = ratio;
    ivs_ = 1.0 / vs;
    g_.setZero(n_);
  }

  // n substeps of length h from (q, q̇, q̈_prev) with the torque held; writes the new state into
  // q_out, v_out, a_out; returns P_NONFINITE if it is not finite (the caller keeps the old state).
  int advance(py::handle q, py::handle v, py::handle a, py::handle tau, int n, double h, py::handle q_out,
              py::handle v_out, py::handle a_out) {
    if (n < 0 || n > MAX_SUBSTEPS)
      bad_value("n: expected a number of substeps in [0, " + std::to_string(MAX_SUBSTEPS) + "], got " +
                std::to_string(n));
    check_positive(h, "h");
    const In iq = vec(q, n_, "q"), iv = vec(v, n_, "v"), ia = vec(a, n_, "a"), itau = vec(tau, n_, "tau");
    auto qo = out_vec(q_out, n_, "q_out");
    auto vo = out_vec(v_out, n_, "v_out");
    auto ao = out_vec(a_out, n_, "a_out");
    iq.into(q0_);
    iv.into(v_);
    ia.into(a_);
    itau.into(tau_);
    integrate(n, h);
    qo = q1_;
    vo = v_;
    ao = a_;
    return (q1_.allFinite() && v_.allFinite()) ? 0 : P_NONFINITE;
  }

 private:
  static double check_width(double width) {
    check_positive(width, "width");
    return width;
  }

  void integrate(int n, double h) {
    const VectorXd &tau = tau_;
    if (h != h_coef_) coefficients(h);
    const double hh = 0.5 * h, w2 = 0.5 * w_, w3 = 3.0 * w_;
    qm_ = q0_ + hh * v_;
    for (int i = 0; i < n; ++i) {
      vm_ = v_ + hh * a_;
      if (mode_ == 2 && stribeck_) {
        for (Eigen::Index j = 0; j < n_; ++j) {
          const double s = std::tanh(v_[j] * iw_), u = v_[j] * ivs_;
          const double g = f_[j] + (ratio_ * f_[j] - f_[j]) * std::exp(-u * u);
          g_[j] = g;
          model_.armature[j] = (arm0_[j] + h * d_[j]) + h * g * iw_ * (1.0 - s * s);
          te_[j] = tau[j] - d_[j] * v_[j] - g * s;
        }
      } else if (mode_ == 2) {
        t_ = (v_ * iw_).array().tanh();
        model_.armature = (c0_.array() - c1_.array() * t_.array() * t_.array()).matrix();
        te_ = (tau.array() - d_.array() * v_.array() - f_.array() * t_.array()).matrix();
      } else {
        te_ = (tau.array() - d_.array() * v_.array()).matrix();
      }
      a_ = pinocchio::aba(model_, data_, RefC(qm_), RefC(vm_), RefC(te_));
      vn_ = v_ + h * a_;
      if (mode_ == 2) {
        bool kink = false;
        for (Eigen::Index j = 0; j < n_ && !kink; ++j) {
          const double x = v_[j], y = vn_[j];
          kink = (x * y < 0.0 && std::abs(y) > w_) ||
                 (std::abs(y - x) > w2 && std::min(std::abs(x), std::abs(y)) < w3);
        }
        if (kink) newton(tau, h);
      }
      v_ = vn_;
      if (i + 1 < n) qm_ += h * v_;
    }
    q1_ = qm_ + hh * v_;
  }

  void coefficients(double h) {
    c0_ = arm0_ + h * (d_ + fw_);
    c1_ = h * fw_;
    if (mode_ == 1)
      model_.armature = arm0_ + h * d_;
    else if (mode_ == 0)
      model_.armature = arm0_;
    h_coef_ = h;
  }

  // Newton iterations on (M + h D_k)(x − q̇) = h (τ − nle − F(x_k) − D_k (q̇ − x_k)), joints that
  // crossed zero beyond w restarted from 0 (PinocchioPlant's Newton step); sets vn_ and a_
  void newton(const VectorXd &tau, double h) {
    const double tol = 1e-3 * w_;
    // the Coulomb level of the substep: f, or the Stribeck g(q̇) of the substep's start
    const VectorXd &f = stribeck_ ? g_ : f_;
    fwk_ = f * iw_;
    vk_ = vn_;
    for (Eigen::Index j = 0; j < n_; ++j)
      if (v_[j] * vn_[j] < 0.0 && std::abs(vn_[j]) > w_) vk_[j] = 0.0;
    for (int it = 0; it < max_newton_; ++it) {
      t_ = (vk_ * iw_).array().tanh();
      s2_ = (1.0 - t_.array() * t_.array()).matrix();
      model_.armature = (arm0_.array() + h * d_.array() + h * fwk_.array() * s2_.array()).matrix();
      te_ = (tau.array() - d_.array() * vk_.array() - f.array() * t_.array() -
             (d_.array() + fwk_.array() * s2_.array()) * (v_.array() - vk_.array()))
                .matrix();
      a_ = pinocchio::aba(model_, data_, RefC(qm_), RefC(vm_), RefC(te_));
      vn_ = v_ + h * a_;
      bool cross = false;
      for (Eigen::Index j = 0; j < n_; ++j) {
        if (vk_[j] * vn_[j] < 0.0 && std::abs(vn_[j]) > w_) {
          vn_[j] = 0.0;
          cross = true;
        }
      }
      if (!cross && (vn_ - vk_).cwiseAbs().maxCoeff() <= tol) break;
      vk_ = vn_;
    }
    a_ = (vn_ - v_) / h;
  }

  Model model_;
  Data data_;
  Eigen::Index n_;
  double w_, iw_;
  int max_newton_, mode_ = 0;
  double h_coef_ = -1.0;
  bool stribeck_ = false;
  double ratio_ = 1.0, ivs_ = 0.0;
  VectorXd qm_, vm_, v_, a_, vn_, te_, vk_, t_, s2_, d_, f_, fw_, arm0_, c0_, c1_, q0_, q1_, tau_, g_, fwk_;
};


// ---------------------------------------------------------------------------------------------
// One Cartesian control period (control/core/loop.py: CartesianLoop.step): the guidance update,
// then the adaptive torque for q_d = q + e_θ, q̇_d, q̈_d — the two kernels back to back, one call.
// Returns the guidance flags | the controller's flags << STEP_CONTROLLER_SHIFT (any number of
// joints: which joints were limited is column X_LIMITED of X, not a bit of the flags).
// ---------------------------------------------------------------------------------------------

// Checked: both kernels constructed, the same joint count, and everything each half checks (the
// controller's outputs first: nothing is written unless every argument is good).
int cartesian_step(py::handle guidance, py::handle controller, py::handle q, py::handle dq, py::handle p_d,
                   py::handle R_d, py::handle v_d, py::handle w_d, py::handle a_d, py::handle dw_d, double dt,
                   py::handle weights, py::handle X, py::handle e_x, py::handle info, py::handle out) {
  GuidanceKernel &g = constructed<GuidanceKernel>(guidance, "GuidanceKernel");
  AdaptiveKernel &c = constructed<AdaptiveKernel>(controller, "AdaptiveKernel");
  if (g.nv() != c.nv())
    bad_value("controller: expected " + std::to_string(g.nv()) + " joints (the guidance's), got " +
              std::to_string(c.nv()));
  AdaptiveKernel::Outputs o = c.outputs(dt, weights, out);
  const int gflags = g.update(q, dq, p_d, R_d, v_d, w_d, a_d, dw_d, X, e_x, info);
  if (gflags & (G_NONFINITE | G_REDIRECT)) return gflags;  // the caller takes over
  const MatrixXd &Xg = g.x();
  thread_local VectorXd qd, dqd, ddqd;
  qd = g.q() + Xg.col(0);
  dqd = Xg.col(1);
  ddqd = Xg.col(2);
  return gflags | (c.step_from(g.q(), g.dq(), qd, dqd, ddqd, dt, o.w, o.out) << STEP_CONTROLLER_SHIFT);
}

// a member function bound with its `self` checked by constructed<T> (a TypeError, not a crash,
// for an object that is not a constructed kernel)
template <class T, class R, class... A>
auto checked(R (T::*f)(A...), const char *cls) {
  return [f, cls](py::handle self, A... a) -> R { return (constructed<T>(self, cls).*f)(std::forward<A>(a)...); };
}
template <class T, class R, class... A>
auto checked(R (T::*f)(A...) const, const char *cls) {
  return [f, cls](py::handle self, A... a) -> R { return (constructed<T>(self, cls).*f)(std::forward<A>(a)...); };
}

}  // namespace

PYBIND11_MODULE(_ext, m) {
  m.doc() = "Compiled hot path of the youBot control loop (see control.core.fastpath)";
  m.attr("PINOCCHIO_VERSION") = PINOCCHIO_VERSION;
  py::class_<AdaptiveKernel>(m, "AdaptiveKernel")
      .def(py::init<const Spec &, const Spec &, bool, bool, double, double, double, double, bool, bool, bool,
                    const VectorXd &, const VectorXd &, const VectorXd &, const VectorXd &>())
      .def_property_readonly("rows", checked(&AdaptiveKernel::rows, "AdaptiveKernel"))
      .def("set_nn", checked(&AdaptiveKernel::set_nn, "AdaptiveKernel"))
      .def("set_damping_gain", checked(&AdaptiveKernel::set_damping_gain, "AdaptiveKernel"))
      .def("step", checked(&AdaptiveKernel::step, "AdaptiveKernel"));
  py::class_<GuidanceKernel>(m, "GuidanceKernel")
      .def(py::init<const Spec &, int, const RowMat &, const VectorXd &, double, double, int, double, const VectorXd &,
                    const VectorXd &, double>())
      .def("update", checked(&GuidanceKernel::update, "GuidanceKernel"))
      .def("last_pose", checked(&GuidanceKernel::last_pose, "GuidanceKernel"))
      .def("last_jacobian", checked(&GuidanceKernel::last_jacobian, "GuidanceKernel"));
  py::class_<PlantKernel>(m, "PlantKernel")
      .def(py::init<const Spec &, double, int>())
      .def("set_truth", checked(&PlantKernel::set_truth, "PlantKernel"))
      .def("set_stribeck", checked(&PlantKernel::set_stribeck, "PlantKernel"))
      .def("advance", checked(&PlantKernel::advance, "PlantKernel"));
  m.def("cartesian_step", &cartesian_step, "guidance update + adaptive torque in one call (control.core.loop)");
  // the contract (namespace contract): every integer by name, their names, the joint type codes
  py::list names;
  for (const auto &[name, value] : contract::INTEGERS) {
    m.attr(name) = value;
    names.append(name);
  }
  m.attr("CONSTANTS") = py::tuple(names);
  py::dict types;
  for (const auto &[name, code] : contract::JOINT_TYPES) types[name] = code;
  m.attr("JOINT_TYPES") = types;
}
