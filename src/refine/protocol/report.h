#pragma once
// The per-step table (the paper's table 1) and the JSON report.
#include <string>
#include <utility>
#include <vector>

#include "refine/protocol/protocol.h"

namespace refine {

std::string table_header();
std::string table_row(const StepRow& row);

// Parameters are (name, value-as-JSON) pairs so that the caller decides what to echo.
void write_report(const std::string& path, const ProtocolResult& result,
                  const std::vector<std::pair<std::string, std::string>>& parameters);

std::string json_string(const std::string& s);

}  // namespace refine
