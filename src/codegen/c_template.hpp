#pragma once
// Specialising a C template (internal): the fixed C of a generated file, written once as real C
// (src/codegen/c/evaluator.c) and turned into the text of one law's file.
#include <map>
#include <string>
#include <string_view>

namespace empc::codegen {

/// The text of `templ` after its preamble (up to and including its first line that starts with
/// `/* ---`), with
/// * each `#if NAME` / `#if !NAME`, `#else`, `#endif` on a name of `features` resolved: the lines of
///   the branches not taken and the directives themselves are dropped (nesting allowed);
/// * every identifier that is a key of `values` replaced by its value;
/// * every other identifier that starts with `empc_` or `EMPC_` given `prefix` + `_` or `macro` + `_`
///   instead.
/// Throws empc::Error for a template without preamble line, an #if on a name that is not a feature,
/// or an unbalanced #if / #else / #endif (a fault of the template, not of the user's input).
std::string specialise_c_template(std::string_view templ, const std::map<std::string, bool>& features,
                                  const std::map<std::string, std::string>& values, const std::string& prefix,
                                  const std::string& macro);

}  // namespace empc::codegen
