#pragma once
// What a solution file holds besides its regions (kind, sizes, parameter set, MPC data, observer,
// diagnostics), as one JSON object shared by both file formats: the JSON text format (version 1)
// writes it with "regions" as its last key, the binary format (version 2) stores it as its metadata
// section. Internal to the explicit stage.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "empc/explicit/solution_file.hpp"

namespace empc::explicit_ {

// The ranges of n, m and p in a solution file.
inline constexpr long kMaxVariables = 1L << 20, kMaxConstraints = 1L << 24, kMaxParameters = 1L << 20;

/// Every key but "regions".
nlohmann::ordered_json solution_metadata(const SolutionFile& file);

/// Reads every key but "regions" into a SolutionFile (no regions yet). `extra_keys` are allowed
/// besides the metadata's own (the JSON format's "regions"). Throws InputError naming path and key.
SolutionFile read_solution_metadata(const nlohmann::json& j, const std::string& path,
                                    const std::vector<std::string>& extra_keys);

/// After the regions are read: every neighbour names a region or -1, and their number is the
/// diagnostics' count.
void check_region_references(const SolutionFile& file, const std::string& path);

}  // namespace empc::explicit_
