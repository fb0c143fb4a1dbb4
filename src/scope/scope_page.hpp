#pragma once
// The page ctracc-scope serves at / (private to the scope module).

#include <string>

namespace ctracc::scope {

/// HTML with its script inline; it loads /chart.js and follows /events (no other origin).
const std::string& scope_page_html();

}  // namespace ctracc::scope
