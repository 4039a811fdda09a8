// generate_online_c: the tables of the condensed QP, then the four files (online_tables.hpp).
#include "empc/codegen/online_codegen.hpp"

#include "codegen/c_names.hpp"
#include "codegen/online_tables.hpp"

namespace empc::codegen {

GeneratedOnlineCode generate_online_c(const mpc::ParametricQp& qp, Index n_output,
                                      const OnlineCodegenSettings& settings, const IterationMeasurement* measured,
                                      const IterationCertificate* certificate) {
  OnlineCodegenSettings o = settings;
  if (o.parameter_names.empty()) o.parameter_names = qp.parameter_names;
  OnlineTables t = make_online_tables(qp, n_output, o);
  if (measured) t.report.iterations = *measured;
  if (certificate) {
    t.report.certificate = *certificate;
    t.report.certificate_tried = true;
  }
  GeneratedOnlineCode out;
  out.report = t.report;
  out.code.prefix = o.prefix;
  out.code.stats.n_parameter = t.p;
  out.code.stats.n_output = t.q;
  out.code.stats.table_bytes = t.report.table_bytes;
  out.code.header = write_online_header(t, o);
  out.code.source = write_online_source(t, o);
  out.code.example_main = write_online_example(t, o);
  out.code.cmake = write_online_cmake(t, o);
  return out;
}

GeneratedOnlineCode generate_online_c(const mpc::CondensedMpc& cm, const OnlineCodegenSettings& settings,
                                      const IterationMeasurement* measured, const IterationCertificate* certificate) {
  return generate_online_c(cm.qp, cm.nu, settings, measured, certificate);
}

std::vector<std::string> write_generated(const std::string& folder, const GeneratedOnlineCode& code) {
  return write_generated(folder, code.code);
}

}  // namespace empc::codegen
