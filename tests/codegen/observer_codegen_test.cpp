#include "empc/codegen/observer_codegen.hpp"

#include <gtest/gtest.h>

#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "codegen/codegen_support.hpp"
#include "empc/core/atomic_file.hpp"
#include "empc/core/error.hpp"
#include "empc/explicit/explicit_controller.hpp"
#include "empc/model/lqr.hpp"
#include "empc/mpc/disturbance.hpp"
#include "empc/mpc/mpc_problem.hpp"
#include "empc/mpqp/mpqp_solver.hpp"

namespace empc::codegen {
namespace {

// ---------------------------------------------------------------------------------------------
// The flexible joint (FJ-5) with an input disturbance: its observer and the law's layout.

struct ObserverCase {
  model::DiscreteLti sys;
  mpc::AugmentedObserver observer;
  mpc::ParameterLayout layout;
};

const ObserverCase& fj5_input_observer() {
  static const ObserverCase c = [] {
    ObserverCase o;
    mpc::MpcProblem problem = mpc::flexible_joint_benchmark(5);
    problem.disturbance = "input";
    o.sys = problem.model;
    o.observer = mpc::design_observer(o.sys, mpc::disturbance_model(o.sys, "input"), {});
    o.layout = mpc::condense(problem).layout;
    return o;
  }();
  return c;
}

// A fixed run of the linear plant under a constant input disturbance: x+ = A x + B (u + d_true),
// u = -K x + a slow excitation (K: an LQR gain, so that the run stays bounded), x measured exactly.
// Sample k hands the observer x_k and u_{k-1} (u_{-1} = 0) and the law r_k.
struct ObserverSamples {
  std::vector<Vector> x_meas, u_prev, r;
};

constexpr double kTrueDisturbance = 0.1;

ObserverSamples observer_plant_run(const model::DiscreteLti& sys, Index nr, int steps) {
  const Index nx = sys.nx(), nu = sys.nu();
  const model::LqrGain lqr = model::dlqr(sys.A, sys.B, Matrix::Identity(nx, nx), Matrix::Identity(nu, nu));
  ObserverSamples run;
  Vector x = Vector::Zero(nx);
  x(0) = 0.2;
  x(1) = -0.05;
  Vector u_prev = Vector::Zero(nu);
  for (int k = 0; k < steps; ++k) {
    run.x_meas.push_back(x);
    run.u_prev.push_back(u_prev);
    run.r.push_back(Vector::Constant(nr, k < steps / 2 ? 0.3 : -0.2));
    Vector u = -lqr.K * x;
    u.array() += 0.2 * std::sin(0.07 * k);
    x = sys.A * x + sys.B * (u.array() + kTrueDisturbance).matrix();
    u_prev = u;
  }
  return run;
}

// The observer's equations, written out here (docs/codegen.md): z = [x_0; 0] at the first sample,
// then pred = A z + B u_prev, innovation = C_x x_meas - C pred, z = pred + L innovation; theta from
// the layout.
struct ObserverStep {
  Vector z, theta;
};

std::vector<ObserverStep> observer_reference_run(const mpc::AugmentedObserver& ob, const mpc::ParameterLayout& lay,
                                                 const ObserverSamples& run) {
  const Index nx = ob.nx, nd = ob.nd;
  std::vector<ObserverStep> out;
  Vector z(nx + nd);
  for (std::size_t k = 0; k < run.x_meas.size(); ++k) {
    const Vector& x = run.x_meas[k];
    if (k == 0) {
      z << x, Vector::Zero(nd);
    } else {
      const Vector pred = ob.A * z + ob.B * run.u_prev[k];
      const Vector innovation = ob.C.leftCols(nx) * x - ob.C * pred;
      z = pred + ob.L * innovation;
    }
    ObserverStep s;
    s.z = z;
    s.theta = Vector::Zero(lay.size());
    s.theta.segment(lay.x_offset, nx) = z.head(nx);
    if (lay.nu_prev > 0) s.theta.segment(lay.u_prev_offset, lay.nu_prev) = run.u_prev[k];
    if (lay.nr > 0) s.theta.segment(lay.r_offset, lay.nr) = run.r[k];
    s.theta.segment(lay.d_offset, nd) = z.tail(nd);
    out.push_back(s);
  }
  return out;
}

// The driver: reads samples "x_meas u_prev r" from argv[1]; for each, update and parameter, and
// writes "z... theta..." to argv[2]; at the end a reset and one update with the last sample's
// x_meas, written as "z...". With `with_law`, it also evaluates the controller `prefix` at theta and
// appends "status u...".
std::string observer_driver(const std::string& prefix, bool with_law) {
  std::string P = prefix;
  for (char& ch : P) ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
  std::string src = with_law ? "#include <stdio.h>\n#include \"@p.h\"\n#include \"@p_observer.h\"\n"
                             : "#include <stdio.h>\n#include \"@p_observer.h\"\n";
  src += R"(typedef @p_observer_real real;
static int read_values(FILE* in, real* v, int n) {
  int i;
  double t;
  for (i = 0; i < n; ++i) {
    if (fscanf(in, "%lf", &t) != 1) return 0;
    v[i] = (real)t;
  }
  return 1;
}
int main(int argc, char** argv) {
  FILE *in, *out;
  @p_observer_state s;
  real x[@P_OBSERVER_NX], u_prev[@P_OBSERVER_NU], r[@P_OBSERVER_NR + 1], theta[@P_OBSERVER_N_THETA];
  int i, n = 0;
  if (argc != 3) return 2;
  in = fopen(argv[1], "r");
  out = fopen(argv[2], "w");
  if (!in || !out) return 2;
  @p_observer_reset(&s);
  while (read_values(in, x, @P_OBSERVER_NX) && read_values(in, u_prev, @P_OBSERVER_NU) &&
         read_values(in, r, @P_OBSERVER_NR)) {
    ++n;
    @p_observer_update(&s, x, u_prev);
    @p_observer_parameter(&s, u_prev, r, theta);
    for (i = 0; i < @P_OBSERVER_NX + @P_OBSERVER_ND; ++i) fprintf(out, "%.17g ", (double)s.z[i]);
    for (i = 0; i < @P_OBSERVER_N_THETA; ++i) fprintf(out, " %.17g", (double)theta[i]);
)";
  if (with_law)
    src += R"(    {
      @p_real u[@P_N_OUTPUT];
      const int status = @p_evaluate(theta, u);
      fprintf(out, " %d", status);
      if (status == @P_FOUND)
        for (i = 0; i < @P_N_OUTPUT; ++i) fprintf(out, " %.17g", (double)u[i]);
    }
)";
  src += R"(    fprintf(out, "\n");
  }
  if (n > 0) {
    @p_observer_reset(&s);
    if (s.started != 0) return 4;
    @p_observer_update(&s, x, u_prev);
    for (i = 0; i < @P_OBSERVER_NX + @P_OBSERVER_ND; ++i) fprintf(out, "%.17g ", (double)s.z[i]);
    fprintf(out, "\n");
  }
  fclose(in);
  return fclose(out) == 0 ? 0 : 3;
}
)";
  return testing::with_prefix(src, prefix, P);
}

struct ObserverCRun {
  std::vector<ObserverStep> steps;
  std::vector<int> status;  ///< with the law: its status per sample
  std::vector<Vector> u;    ///< with the law: its output (empty when outside)
  Vector z_after_reset;
};

std::vector<double> observer_line_numbers(const std::string& line) {
  std::istringstream ls(line);
  std::vector<double> v;
  std::string tok;
  while (ls >> tok) v.push_back(std::strtod(tok.c_str(), nullptr));
  return v;
}

// Writes the observer (and `law`, when given) and the driver into `dir`, compiles them in strict C99,
// runs the driver on `run` and parses its output. Fails the test (and returns empty) on errors.
ObserverCRun compile_and_run_observer(const GeneratedObserver& code, const GeneratedCode* law, const std::string& dir,
                                      const ObserverSamples& run, Index n_output = 0) {
  write_generated_observer(dir, code);
  std::string sources = dir + "/" + code.prefix + "_observer.c " + dir + "/driver.c";
  if (law) {
    write_generated(dir, *law);
    sources += " " + dir + "/" + law->prefix + ".c";
  }
  write_file_atomic(dir + "/driver.c", observer_driver(code.prefix, law != nullptr));
  const std::string exe = dir + "/driver";
  const std::string cmd = "cc -std=c99 -Wall -Wextra -Werror -pedantic -O2 -I" + dir + " " + sources + " -o " + exe;
  if (testing::run_logged(cmd, dir + "/cc.log") != 0) {
    ADD_FAILURE() << "compiling the generated observer failed:\n" << read_file(dir + "/cc.log");
    return {};
  }
  std::string input;
  for (std::size_t k = 0; k < run.x_meas.size(); ++k) {
    for (const Vector* v : {&run.x_meas[k], &run.u_prev[k], &run.r[k]})
      for (Index j = 0; j < v->size(); ++j) input += format_double((*v)(j)) + " ";
    input += "\n";
  }
  write_file_atomic(dir + "/samples.txt", input);
  if (testing::run(exe + " " + dir + "/samples.txt " + dir + "/out.txt") != 0) {
    ADD_FAILURE() << "the observer driver failed";
    return {};
  }
  const Index nz = code.nx + code.nd, nt = code.n_theta;
  ObserverCRun res;
  std::ifstream in(dir + "/out.txt");
  std::string line;
  std::vector<std::string> lines;
  while (std::getline(in, line)) lines.push_back(line);
  if (lines.size() != run.x_meas.size() + 1) {
    ADD_FAILURE() << "the driver wrote " << lines.size() << " lines for " << run.x_meas.size() << " samples";
    return {};
  }
  for (std::size_t k = 0; k < run.x_meas.size(); ++k) {
    const std::vector<double> v = observer_line_numbers(lines[k]);
    const std::size_t need = static_cast<std::size_t>(nz + nt) + (law ? 1 : 0);
    if (v.size() < need) {
      ADD_FAILURE() << "line " << k << ": " << lines[k];
      return {};
    }
    ObserverStep s;
    s.z = Eigen::Map<const Vector>(v.data(), nz);
    s.theta = Eigen::Map<const Vector>(v.data() + nz, nt);
    res.steps.push_back(s);
    if (law) {
      const int status = static_cast<int>(v[static_cast<std::size_t>(nz + nt)]);
      res.status.push_back(status);
      Vector u;
      if (status == 0 && v.size() == need + static_cast<std::size_t>(n_output))
        u = Eigen::Map<const Vector>(v.data() + need, n_output);
      res.u.push_back(u);
    }
  }
  const std::vector<double> last = observer_line_numbers(lines.back());
  if (last.size() == static_cast<std::size_t>(nz)) res.z_after_reset = Eigen::Map<const Vector>(last.data(), nz);
  return res;
}

// Largest over the samples of |a - b|_inf / |b|_inf.
double observer_max_relative_error(const std::vector<ObserverStep>& c, const std::vector<ObserverStep>& ref,
                                   bool theta) {
  double worst = 0.0;
  for (std::size_t k = 0; k < ref.size() && k < c.size(); ++k) {
    const Vector& a = theta ? c[k].theta : c[k].z;
    const Vector& b = theta ? ref[k].theta : ref[k].z;
    worst = std::max(worst, (a - b).lpNorm<Eigen::Infinity>() / std::max(b.lpNorm<Eigen::Infinity>(), 1e-300));
  }
  return worst;
}

constexpr int kObserverSamples = 200;

TEST(ObserverCodegen, HeaderAndSourceHaveTheApi) {
  const ObserverCase& fc = fj5_input_observer();
  CodegenSettings o;
  o.prefix = "fj5";
  o.source = "observer_codegen_test";
  const GeneratedObserver g = generate_observer_c(fc.observer, fc.layout, o);
  EXPECT_EQ(g.prefix, "fj5");
  EXPECT_EQ(g.nx, 4);
  EXPECT_EQ(g.nd, 1);
  EXPECT_EQ(g.nu, 1);
  EXPECT_EQ(g.ny, fc.sys.ny());
  EXPECT_EQ(g.n_theta, fc.layout.size());
  for (const char* s : {"#define FJ5_OBSERVER_NX 4", "#define FJ5_OBSERVER_ND 1", "#define FJ5_OBSERVER_NU 1",
                        "#define FJ5_OBSERVER_N_THETA 7", "typedef double fj5_observer_real;", "} fj5_observer_state;",
                        "void fj5_observer_reset(fj5_observer_state* s);", "void fj5_observer_update(",
                        "void fj5_observer_parameter(", "from observer_codegen_test"})
    EXPECT_NE(g.header.find(s), std::string::npos) << s;
  EXPECT_NE(g.header.find(fmt::format("#define FJ5_OBSERVER_NY {}", fc.sys.ny())), std::string::npos);
  EXPECT_NE(g.source.find("static const fj5_observer_real fj5_observer_A["), std::string::npos);
  EXPECT_NE(g.source.find("static const fj5_observer_real fj5_observer_L["), std::string::npos);
  // No allocation, no standard header, no global state beyond the constant tables.
  for (const char* s : {"malloc", "<stdlib.h>", "<math.h>"}) EXPECT_EQ(g.source.find(s), std::string::npos) << s;
  EXPECT_EQ(g.source.find("#include <"), std::string::npos);
}

TEST(ObserverCodegen, DoubleAgreesWithTheEquationsAndFindsTheDisturbance) {
  if (!testing::have_program("cc")) GTEST_SKIP() << "no host C compiler";
  const ObserverCase& fc = fj5_input_observer();
  const ObserverSamples run = observer_plant_run(fc.sys, fc.layout.nr, kObserverSamples);
  const std::vector<ObserverStep> ref = observer_reference_run(fc.observer, fc.layout, run);
  CodegenSettings o;
  o.prefix = "fj_obs";
  o.real = RealType::float64;
  const GeneratedObserver g = generate_observer_c(fc.observer, fc.layout, o);
  const ObserverCRun c = compile_and_run_observer(g, nullptr, testing::temp_folder("observer_double"), run);
  ASSERT_EQ(c.steps.size(), ref.size());
  const double ez = observer_max_relative_error(c.steps, ref, false),
               et = observer_max_relative_error(c.steps, ref, true);
  std::cout << fmt::format("observer, double, {} samples: max relative error z {:.3g}, theta {:.3g}\n",
                           kObserverSamples, ez, et);
  EXPECT_LE(ez, 1e-12);
  EXPECT_LE(et, 1e-12);
  // The estimate finds the plant's disturbance (exact measurements, a stable error dynamics).
  const Vector& z_last = c.steps.back().z;
  std::cout << fmt::format("observer, double: d_hat after {} samples {:.17g} (true {}), error radius {:.6g}\n",
                           kObserverSamples, z_last(fc.observer.nx), kTrueDisturbance, fc.observer.error_radius());
  EXPECT_NEAR(z_last(fc.observer.nx), kTrueDisturbance, 1e-6);
  EXPECT_NEAR(ref.back().z(fc.observer.nx), kTrueDisturbance, 1e-6);
  EXPECT_LE((z_last.head(fc.observer.nx) - run.x_meas.back()).lpNorm<Eigen::Infinity>(), 1e-6);
  // A reset forgets the estimate: the next update starts at [x_meas; 0].
  ASSERT_EQ(c.z_after_reset.size(), fc.observer.nx + fc.observer.nd);
  Vector expected(fc.observer.nx + fc.observer.nd);
  expected << run.x_meas.back(), Vector::Zero(fc.observer.nd);
  EXPECT_EQ(c.z_after_reset, expected);
}

TEST(ObserverCodegen, FloatAgreesWithTheEquations) {
  if (!testing::have_program("cc")) GTEST_SKIP() << "no host C compiler";
  const ObserverCase& fc = fj5_input_observer();
  const ObserverSamples run = observer_plant_run(fc.sys, fc.layout.nr, kObserverSamples);
  const std::vector<ObserverStep> ref = observer_reference_run(fc.observer, fc.layout, run);
  CodegenSettings o;
  o.prefix = "fj_obs_f";
  o.real = RealType::float32;
  const GeneratedObserver g = generate_observer_c(fc.observer, fc.layout, o);
  EXPECT_NE(g.header.find("typedef float fj_obs_f_observer_real;"), std::string::npos);
  const ObserverCRun c = compile_and_run_observer(g, nullptr, testing::temp_folder("observer_float"), run);
  ASSERT_EQ(c.steps.size(), ref.size());
  const double ez = observer_max_relative_error(c.steps, ref, false),
               et = observer_max_relative_error(c.steps, ref, true);
  std::cout << fmt::format("observer, float, {} samples: max relative error z {:.3g}, theta {:.3g}\n", kObserverSamples,
                           ez, et);
  EXPECT_LE(ez, 1e-4);
  EXPECT_LE(et, 1e-4);
}

// The closed loop of offset-free explicit MPC on the plant of observer_plant_run: the observer's
// equations (as observer_reference_run) give theta, the library's law gives u (the previous u when
// theta is outside the feasible set). Returns the samples the observer saw, and the law's outputs.
ObserverSamples observer_closed_loop(const model::DiscreteLti& sys, const mpc::AugmentedObserver& ob,
                                     const mpc::ParameterLayout& lay, const explicit_::ExplicitController& law,
                                     int steps, std::vector<int>& status, std::vector<Vector>& u_law) {
  const Index nx = ob.nx, nd = ob.nd, nu = sys.nu();
  ObserverSamples run;
  Vector x = Vector::Zero(nx), z(nx + nd), u_prev = Vector::Zero(nu), u;
  x(0) = 0.2;
  for (int k = 0; k < steps; ++k) {
    run.x_meas.push_back(x);
    run.u_prev.push_back(u_prev);
    run.r.push_back(Vector::Constant(lay.nr, k < steps / 2 ? 0.3 : -0.2));
    if (k == 0) {
      z << x, Vector::Zero(nd);
    } else {
      const Vector pred = ob.A * z + ob.B * u_prev;
      z = pred + ob.L * (ob.C.leftCols(nx) * x - ob.C * pred);
    }
    Vector theta = Vector::Zero(lay.size());
    theta.segment(lay.x_offset, nx) = z.head(nx);
    if (lay.nu_prev > 0) theta.segment(lay.u_prev_offset, lay.nu_prev) = u_prev;
    if (lay.nr > 0) theta.segment(lay.r_offset, lay.nr) = run.r.back();
    theta.segment(lay.d_offset, nd) = z.tail(nd);
    const explicit_::EvalStatus st = law.evaluate(theta, u);
    status.push_back(static_cast<int>(st));
    if (st != explicit_::EvalStatus::found) u = u_prev;
    u_law.push_back(u);
    x = sys.A * x + sys.B * (u.array() + kTrueDisturbance).matrix();
    u_prev = u;
  }
  return run;
}

// The observer's header and the controller's together in one program: theta from the observer is the
// law's parameter (the header checks N_THETA against N_PARAMETER), and the generated pair replays the
// library's closed loop: the same status and u at every sample.
TEST(ObserverCodegen, ComposesWithTheGeneratedLaw) {
  if (!testing::have_program("cc")) GTEST_SKIP() << "no host C compiler";
  mpc::MpcProblem problem = mpc::flexible_joint_benchmark(3);
  problem.disturbance = "input";
  const mpc::CondensedMpc cm = mpc::condense(problem);
  const mpqp::ExplicitSolution solution = mpqp::solve_mpqp(cm.qp);
  const explicit_::ExplicitController law(solution, cm.nu);
  const mpc::AugmentedObserver ob = mpc::design_observer(problem.model, mpc::disturbance_model(problem.model, "input"));
  CodegenSettings o;
  o.prefix = "fj3d";
  const GeneratedCode law_code = generate_c(law, o);
  const GeneratedObserver g = generate_observer_c(ob, cm.layout, o);
  std::vector<int> status;
  std::vector<Vector> u_law;
  const ObserverSamples run = observer_closed_loop(problem.model, ob, cm.layout, law, 400, status, u_law);
  const ObserverCRun c = compile_and_run_observer(g, &law_code, testing::temp_folder("observer_with_law"), run, cm.nu);
  ASSERT_EQ(c.steps.size(), run.x_meas.size());
  int found = 0;
  double worst = 0.0;
  for (std::size_t k = 0; k < c.steps.size(); ++k) {
    ASSERT_EQ(c.status[k], status[k]) << "sample " << k;
    if (status[k] != 0) continue;
    ++found;
    ASSERT_EQ(c.u[k].size(), cm.nu);
    worst = std::max(worst, std::abs(c.u[k](0) - u_law[k](0)));
    EXPECT_NEAR(c.u[k](0), u_law[k](0), 1e-9) << "sample " << k;
  }
  std::cout << fmt::format(
      "observer and law (FJ-3, double), closed loop of {} samples: {} in the feasible set, max "
      "|du| {:.3g}, d_hat at the end {:.9g}\n",
      c.steps.size(), found, worst, c.steps.back().z(ob.nx));
  EXPECT_EQ(found, static_cast<int>(c.steps.size()));
  // Offset-free: theta settles at the reference despite the disturbance.
  EXPECT_NEAR(run.x_meas.back()(0), -0.2, 1e-5);
  // A law whose parameter is not this theta is refused by the preprocessor.
  const std::string dir = testing::temp_folder("observer_mismatch");
  write_generated(dir, law_code);
  mpc::ParameterLayout wider = cm.layout;
  wider.nr += 1;
  wider.d_offset += 1;
  write_generated_observer(dir, generate_observer_c(ob, wider, o));
  write_file_atomic(dir + "/both.c",
                    "#include \"fj3d.h\"\n#include \"fj3d_observer.h\"\nint main(void) { return 0; }\n");
  EXPECT_NE(testing::run("cc -std=c99 -pedantic -c -I" + dir + " " + dir + "/both.c -o " + dir + "/both.o"), 0);
  write_generated_observer(dir, g);
  EXPECT_EQ(testing::run("cc -std=c99 -Wall -Wextra -Werror -pedantic -c -I" + dir + " " + dir + "/both.c -o " + dir +
                         "/both.o"),
            0);
}

TEST(ObserverCodegen, WritesBothFiles) {
  const ObserverCase& fc = fj5_input_observer();
  CodegenSettings o;
  o.prefix = "written";
  const GeneratedObserver g = generate_observer_c(fc.observer, fc.layout, o);
  const std::string dir = testing::temp_folder("observer_write") + "/sub";
  const std::vector<std::string> paths = write_generated_observer(dir, g);
  ASSERT_EQ(paths.size(), 2u);
  EXPECT_EQ(std::filesystem::path(paths[0]).filename(), "written_observer.h");
  EXPECT_EQ(std::filesystem::path(paths[1]).filename(), "written_observer.c");
  EXPECT_EQ(read_file(paths[0]), g.header);
  EXPECT_EQ(read_file(paths[1]), g.source);
}

// The float observer compiles warning-free for the Cortex-M4F (pedantic C99) and fits in a few hundred
// bytes of flash and its state in the caller's struct.
TEST(ObserverCodegen, CompilesForTheCortexM4) {
  if (!testing::have_program("arm-none-eabi-gcc") || !testing::have_program("arm-none-eabi-size"))
    GTEST_SKIP() << "arm-none-eabi-gcc not installed";
  const ObserverCase& fc = fj5_input_observer();
  CodegenSettings o;
  o.real = RealType::float32;
  const GeneratedObserver g = generate_observer_c(fc.observer, fc.layout, o);
  const std::string dir = testing::temp_folder("observer_arm");
  const std::vector<std::string> paths = write_generated_observer(dir, g);
  const std::string obj = dir + "/observer.o";
  const std::string cmd =
      "arm-none-eabi-gcc -std=c99 -Wall -Wextra -Werror -pedantic -mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 "
      "-mfloat-abi=hard -Os -c " +
      paths[1] + " -o " + obj + " && arm-none-eabi-size -A " + obj;
  ASSERT_EQ(testing::run_logged(cmd, dir + "/cc.log"), 0) << read_file(dir + "/cc.log");
  std::istringstream in(read_file(dir + "/cc.log"));
  std::string line, name;
  long bytes = 0, text = -1, bss = -1, data = -1;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    if (!(ls >> name >> bytes)) continue;
    if (name == ".text") text = bytes;
    if (name == ".bss") bss = bytes;
    if (name == ".data") data = bytes;
  }
  EXPECT_GT(text, 0);
  EXPECT_LT(text, 1024);
  EXPECT_EQ(bss, 0) << "no static state";
  EXPECT_EQ(data, 0);
}

TEST(ObserverCodegen, RefusesMisuse) {
  const ObserverCase& fc = fj5_input_observer();
  const CodegenSettings o;
  auto throws_with = [&](const mpc::AugmentedObserver& ob, const mpc::ParameterLayout& lay, const CodegenSettings& opt,
                         const std::string& text) {
    try {
      generate_observer_c(ob, lay, opt);
      ADD_FAILURE() << "no error; expected one containing '" << text << "'";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
    }
  };
  // An empty observer (no disturbance model).
  throws_with(mpc::AugmentedObserver{}, fc.layout, o, "empty");
  // Layouts that do not match.
  {
    mpc::ParameterLayout lay = fc.layout;
    lay.nd = 2;
    throws_with(fc.observer, lay, o, "disturbances");
  }
  {
    mpc::ParameterLayout lay = fc.layout;
    lay.nx = 3;
    throws_with(fc.observer, lay, o, "states");
  }
  {
    mpc::ParameterLayout lay = fc.layout;
    lay.d_offset = -1;
    throws_with(fc.observer, lay, o, "no disturbance");
  }
  {
    mpc::ParameterLayout lay = fc.layout;
    lay.r_offset = lay.x_offset;  // r on top of x
    throws_with(fc.observer, lay, o, "overlap");
  }
  {
    mpc::ParameterLayout lay = fc.layout;
    ASSERT_GE(lay.u_prev_offset, 0);
    lay.nu_prev = 2;  // the observer has one input
    throws_with(fc.observer, lay, o, "u_prev");
  }
  // Observers whose sizes disagree or whose observer_line_numbers are not finite.
  {
    mpc::AugmentedObserver ob = fc.observer;
    ob.L = ob.L.leftCols(0);
    EXPECT_THROW(generate_observer_c(ob, fc.layout, o), Error);
  }
  {
    mpc::AugmentedObserver ob = fc.observer;
    ob.A(0, 0) = std::numeric_limits<double>::quiet_NaN();
    EXPECT_THROW(generate_observer_c(ob, fc.layout, o), Error);
  }
  {
    mpc::AugmentedObserver ob = fc.observer;
    ob.L(0, 0) = 1e300;  // finite, but not a float
    CodegenSettings of = o;
    of.real = RealType::float32;
    throws_with(ob, fc.layout, of, "L(0, 0)");
    EXPECT_NO_THROW(generate_observer_c(ob, fc.layout, o));
  }
  // Prefixes that are no C identifier.
  for (const char* bad : {"", "1abc", "my-prefix", "int", "a b"}) {
    CodegenSettings ob = o;
    ob.prefix = bad;
    throws_with(fc.observer, fc.layout, ob, "prefix");
  }
}

}  // namespace
}  // namespace empc::codegen
