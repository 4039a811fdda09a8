// The generated online MPC (float) cross-compiled for the Cortex-M4F: its size (arm-none-eabi-size),
// and run on QEMU's mps2-an386 board (the harness of tests/codegen/cortex_m4/), where it must give the
// hosted float build's answers bit for bit and the library's within the float tolerance. QEMU counts
// instructions, not cycles: with -icount shift=6 every instruction advances the virtual clock by 64 ns,
// and SysTick (the processor clock, 25 MHz) by 1.6 ticks, so a solve's SysTick ticks give its
// instruction count to within one (checked in the program on a loop of known length).
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <iostream>
#include <map>
#include <memory>
#include <random>

#include "codegen/online_support.hpp"
#include "empc/mpc/mpc_problem.hpp"

namespace empc::codegen {
namespace online_cortex_m4_test {

struct Emulated {
  int status = -1, iterations = -1;
  long instructions = -1;
  Vector u;
};

const mpc::CondensedMpc& fj(int horizon) {
  static std::map<int, std::unique_ptr<mpc::CondensedMpc>> cache;
  auto& slot = cache[horizon];
  if (!slot) slot = std::make_unique<mpc::CondensedMpc>(mpc::condense(mpc::flexible_joint_benchmark(horizon)));
  return *slot;
}

GeneratedOnlineCode float_code(int horizon) {
  OnlineCodegenSettings o;
  o.prefix = fmt::format("m4_fj{}", horizon);
  o.real = RealType::float32;
  o.source = fmt::format("FJ-{}", horizon);
  return generate_online_c(fj(horizon), o);
}

// The emulated program: per parameter "status iterations instructions bits...", the outputs' IEEE bits.
std::string emulated_main(const std::string& prefix, const std::vector<Vector>& thetas) {
  std::string P = prefix;
  for (char& c : P) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  std::string src = "#include <stdint.h>\n#include \"" + prefix + ".h\"\nvoid semihost_write0(const char* text);\n";
  src += fmt::format("static const {}_real params[{}][{}_N_PARAMETER] = {{\n", prefix, thetas.size(), P);
  for (const Vector& t : thetas) {
    src += "  {";
    for (Index j = 0; j < t.size(); ++j) src += (j ? ", " : "") + c_literal(t(j), true);
    src += "},\n";
  }
  src += "};\n";
  src += testing::with_prefix(R"(#define SYST_CSR (*(volatile uint32_t *)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018u)
static @p_workspace work;
static char *put(char *at, uint32_t v) {
  char digits[10];
  int n = 0;
  do {
    digits[n++] = (char)('0' + v % 10u);
    v /= 10u;
  } while (v);
  while (n) *at++ = digits[--n];
  *at++ = ' ';
  return at;
}
static char *hex(char *at, uint32_t v) {
  int i;
  for (i = 0; i < 8; ++i) at[i] = "0123456789abcdef"[(v >> (28 - 4 * i)) & 15u];
  at[8] = ' ';
  return at + 9;
}
static void loop(int n) {
  while (n--) __asm__ volatile("nop");
}
/* SysTick ticks of loop(n) (its body: three instructions per pass). */
static uint32_t ticks_of_loop(int n) {
  const uint32_t a = SYST_CVR;
  loop(n);
  return (a - SYST_CVR) & 0xFFFFFFu;
}
int main(void) {
  char line[64 + 9 * @P_N_OUTPUT];
  unsigned long k;
  uint32_t per_kilo;
  int i;
  SYST_RVR = 0xFFFFFFu;
  SYST_CVR = 0u;
  SYST_CSR = 5u; /* enabled, processor clock, no interrupt */
  /* Ticks per 3000 instructions: the difference of two loops removes the call's overhead. */
  per_kilo = ticks_of_loop(2000) - ticks_of_loop(1000);
  {
    char *at = put(line, per_kilo);
    at[-1] = '\n';
    *at = 0;
    semihost_write0(line);
  }
  for (k = 0; k < sizeof params / sizeof params[0]; ++k) {
    @p_real u[@P_N_OUTPUT];
    int status, iterations = -1;
    uint32_t t0, t1;
    char *at;
    for (i = 0; i < @P_N_OUTPUT; ++i) u[i] = (@p_real)99;
    t0 = SYST_CVR;
    status = @p_solve(params[k], u, &work, &iterations);
    t1 = SYST_CVR;
    at = put(line, (uint32_t)status);
    at = put(at, (uint32_t)iterations);
    at = put(at, (t0 - t1) & 0xFFFFFFu);
    for (i = 0; i < @P_N_OUTPUT; ++i) {
      union {
        float f;
        uint32_t bits;
      } b;
      b.f = u[i];
      at = hex(at, b.bits);
    }
    at[-1] = '\n';
    *at = 0;
    semihost_write0(line);
  }
  return 0;
}
)",
                              prefix, P);
  return src;
}

const std::string kCpu = "-mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard -Os -ffreestanding";

// Builds the controller with the harness and runs it under QEMU; the instruction counts from SysTick.
std::vector<Emulated> run_emulated(const GeneratedOnlineCode& code, const std::string& dir,
                                   const std::vector<Vector>& thetas) {
  std::vector<Emulated> out;
  write_generated(dir, code);
  const std::string& prefix = code.code.prefix;
  write_file_atomic(dir + "/emulated_main.c", emulated_main(prefix, thetas));
  const std::string harness = std::string(EMPC_SOURCE_DIR) + "/tests/codegen/cortex_m4";
  const std::string elf = dir + "/controller.elf";
  const std::string cc = fmt::format(
      "arm-none-eabi-gcc {0} -std=c99 -Wall -Wextra -Werror -pedantic -c {1}/{2}.c -o {1}/controller.o && "
      "arm-none-eabi-gcc {0} -std=gnu99 -Wall -Wextra -Werror -I{1} -c {1}/emulated_main.c -o {1}/main.o && "
      "arm-none-eabi-gcc {0} -std=gnu99 -Wall -Wextra -Werror -c {3}/startup.c -o {1}/startup.o && "
      "arm-none-eabi-gcc {0} -nostdlib -T {3}/mps2_an386.ld {1}/startup.o {1}/main.o {1}/controller.o -lgcc -o {4}",
      kCpu, dir, prefix, harness, elf);
  if (testing::run_logged(cc, dir + "/cc.log") != 0) {
    ADD_FAILURE() << "building for the Cortex-M4F failed:\n" << read_file(dir + "/cc.log");
    return out;
  }
  const std::string result = dir + "/semihosting.txt";
  const std::string qemu = fmt::format(
      "timeout 300 qemu-system-arm -M mps2-an386 -icount shift=6 -display none -monitor none -serial none "
      "-semihosting-config enable=on,target=native,chardev=sh -chardev file,id=sh,path={} -kernel {}",
      result, elf);
  if (const int rc = testing::run_logged(qemu, dir + "/qemu.log"); rc != 0) {
    ADD_FAILURE() << "qemu-system-arm failed (" << rc << "):\n" << read_file(dir + "/qemu.log");
    return out;
  }
  std::istringstream in(read_file(result));
  long per_3000 = 0;
  in >> per_3000;
  // 1.6 ticks per instruction; a reading of SysTick rounds to whole ticks.
  EXPECT_NEAR(per_3000, 4800, 2) << "SysTick ticks of 3000 instructions at -icount shift=6";
  const Index q = code.report.n_output;
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    Emulated e;
    long ticks = 0;
    ls >> e.status >> e.iterations >> ticks;
    e.instructions = (ticks * 5 + 4) / 8;  // to the nearest instruction
    e.u.resize(q);
    for (Index i = 0; i < q; ++i) {
      std::string h;
      ls >> h;
      const auto bits = static_cast<std::uint32_t>(std::stoul(h, nullptr, 16));
      float f;
      std::memcpy(&f, &bits, sizeof f);
      e.u(i) = f;
    }
    out.push_back(e);
  }
  EXPECT_EQ(out.size(), thetas.size());
  return out;
}

// Parameters as floats: `feasible` in the feasible set (by the library) and `outside` not, from the
// enlarged parameter box.
std::vector<Vector> mixed_samples(const mpc::CondensedMpc& cm, std::size_t feasible, std::size_t outside,
                                  unsigned seed) {
  auto pool = testing::online_samples(cm.qp, 40 * (feasible + outside), seed);
  for (Vector& t : pool)
    for (Index j = 0; j < t.size(); ++j) t(j) = static_cast<double>(static_cast<float>(t(j)));
  const auto lib = testing::library_answers(cm.qp, cm.nu, pool);
  std::vector<Vector> in, out;
  for (std::size_t i = 0; i < pool.size(); ++i) {
    if (lib[i].status == 0 && in.size() < feasible) in.push_back(pool[i]);
    if (lib[i].status == 1 && out.size() < outside) out.push_back(pool[i]);
  }
  in.insert(in.end(), out.begin(), out.end());
  return in;
}

// FJ-10 (and FJ-5, FJ-20 for their instruction counts) under emulation: the hosted float build bit for
// bit, the library's status and u within 1e-4.
TEST(CortexM4Online, EmulatedFloatSolverAgreesWithTheLibrary) {
  if (!testing::have_program("arm-none-eabi-gcc") || !testing::have_program("qemu-system-arm"))
    GTEST_SKIP() << "arm-none-eabi-gcc or qemu-system-arm not installed";
  if (!testing::have_program("cc")) GTEST_SKIP() << "no host C compiler (cc)";
  for (const int horizon : {5, 10, 20}) {
    SCOPED_TRACE(horizon);
    const auto& cm = fj(horizon);
    const auto thetas = mixed_samples(cm, 200, 100, 20 + static_cast<unsigned>(horizon));
    ASSERT_EQ(thetas.size(), 300u);
    const auto code = float_code(horizon);
    const auto em = run_emulated(code, testing::temp_folder(fmt::format("online_qemu_fj{}", horizon)), thetas);
    ASSERT_EQ(em.size(), thetas.size());
    const auto hosted =
        testing::compile_and_run_online(code, testing::temp_folder(fmt::format("online_host_fj{}", horizon)), thetas);
    ASSERT_EQ(hosted.size(), thetas.size());
    const auto lib = testing::library_answers(cm.qp, cm.nu, thetas);
    long differ = 0;
    double max_du = 0;
    std::vector<long> per_solve, per_iteration;
    for (std::size_t i = 0; i < thetas.size(); ++i) {
      EXPECT_EQ(em[i].status, hosted[i].status) << "sample " << i;
      EXPECT_EQ(em[i].iterations, hosted[i].iterations) << "sample " << i;
      EXPECT_EQ(em[i].u, hosted[i].u) << "sample " << i;  // bit for bit (both IEEE single, no contraction)
      if (em[i].status != lib[i].status) {
        ++differ;
        continue;
      }
      if (em[i].status == 0) {
        max_du = std::max(max_du, (em[i].u - lib[i].u).cwiseAbs().maxCoeff());
        per_solve.push_back(em[i].instructions);
        if (em[i].iterations > 0) per_iteration.push_back(em[i].instructions / em[i].iterations);
      }
    }
    EXPECT_LE(differ, 3) << "of 300";
    EXPECT_LE(max_du, 1e-4);
    ASSERT_FALSE(per_solve.empty());
    std::sort(per_solve.begin(), per_solve.end());
    std::sort(per_iteration.begin(), per_iteration.end());
    int max_it = 0;
    for (const auto& e : em)
      if (e.status == 0) max_it = std::max(max_it, e.iterations);
    std::cout << "[ Cortex-M4F emulated online ] FJ-" << horizon << " float: " << thetas.size() << " parameters ("
              << per_solve.size() << " feasible in both), " << differ
              << " with another status than the library, max |du| " << max_du << "; instructions per solve: median "
              << per_solve[per_solve.size() / 2] << ", max " << per_solve.back() << " (max " << max_it
              << " iterations); per iteration median "
              << (per_iteration.empty() ? 0 : per_iteration[per_iteration.size() / 2]) << "\n";
  }
}

struct ArmSize {
  long text = 0, rodata = 0, data = 0, bss = 0;
  long stack_bound = 0;  // the sum of every function's frame (-fstack-usage): no call chain uses more
};

ArmSize arm_size(const GeneratedOnlineCode& code, const std::string& dir) {
  write_generated(dir, code);
  ArmSize s;
  const std::string obj = dir + "/" + code.code.prefix + ".o";
  const std::string cmd = fmt::format(
      "cd {1} && arm-none-eabi-gcc -std=c99 -Wall -Wextra -Werror -pedantic -fstack-usage {0} -c {1}/{2}.c -o {3} && "
      "arm-none-eabi-size -A {3}",
      kCpu, dir, code.code.prefix, obj);
  if (testing::run_logged(cmd, dir + "/size.txt") != 0) {
    ADD_FAILURE() << "arm-none-eabi-gcc failed:\n" << read_file(dir + "/size.txt");
    return s;
  }
  std::istringstream in(read_file(dir + "/size.txt"));
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string name;
    long size = 0;
    if (!(ls >> name >> size)) continue;
    if (name.rfind(".text", 0) == 0) s.text += size;
    if (name.rfind(".rodata", 0) == 0) s.rodata += size;
    if (name.rfind(".data", 0) == 0) s.data += size;
    if (name.rfind(".bss", 0) == 0) s.bss += size;
  }
  // Lines "file:line:col:function<TAB>bytes<TAB>static".
  std::istringstream su(read_file(dir + "/" + code.code.prefix + ".su"));
  while (std::getline(su, line)) {
    const auto tab = line.find('\t');
    if (tab == std::string::npos) continue;
    EXPECT_NE(line.find("static", tab), std::string::npos) << line;  // no dynamic stack
    s.stack_bound += std::stol(line.substr(tab + 1));
  }
  return s;
}

// Flash (.text + .rodata) and RAM (.bss: the static workspace) of the float solver for FJ-5, FJ-10 and
// FJ-20; the tables are the generator's count, the workspace its size.
TEST(CortexM4Online, FlashAndRam) {
  if (!testing::have_program("arm-none-eabi-gcc") || !testing::have_program("arm-none-eabi-size"))
    GTEST_SKIP() << "arm-none-eabi-gcc not installed";
  for (const int horizon : {5, 10, 20}) {
    const auto code = float_code(horizon);
    const ArmSize s = arm_size(code, testing::temp_folder(fmt::format("online_size_fj{}", horizon)));
    const auto& r = code.report;
    EXPECT_EQ(s.rodata, static_cast<long>(r.table_bytes)) << horizon;
    EXPECT_EQ(s.bss, static_cast<long>(r.workspace_bytes)) << horizon;
    EXPECT_EQ(s.data, 0) << horizon;
    EXPECT_LT(s.text, 4096) << horizon;
    EXPECT_GT(s.stack_bound, 0) << horizon;
    EXPECT_LT(s.stack_bound, 512) << horizon;
    std::cout << "[ Cortex-M4F online ] FJ-" << horizon << " float: n " << r.n_variable << ", m " << r.n_constraint
              << ": .text " << s.text << " .rodata " << s.rodata << " .bss " << s.bss << " .data " << s.data
              << ", flash " << s.text + s.rodata << " B, RAM " << s.bss + s.data << " B + stack at most "
              << s.stack_bound << " B\n";
  }
}

}  // namespace online_cortex_m4_test
}  // namespace empc::codegen
