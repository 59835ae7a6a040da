#pragma once
// Number formatting shared by error messages and programs. Not API.

#include <string>

namespace plantkit::detail {

/// Shortest text that reads back to the same double ("0.1", "-3.3333333333333335", "nan").
std::string format_double(double v);

}  // namespace plantkit::detail
