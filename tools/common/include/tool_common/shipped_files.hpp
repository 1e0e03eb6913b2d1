// Files a tool ships beside its executable (the plot scripts), found where the tool runs from.
#pragma once

#include <string>
#include <string_view>

namespace tjc::tools {

// The shipped file `name`: in the install's data folder (<the executable's folder>/../share/tjc/
// plot/name after `cmake --install` or from the .deb, TJC_SHIPPED_PLOT_DIR) when it is there,
// else `build_tree_path` (the source tree's copy, for a tool run from its build folder).
std::string shipped_plot_script(std::string_view name, const char* build_tree_path);

// The same with the executable's path given (tests): /proc/self/exe's target in the tools.
std::string shipped_plot_script_for(const std::string& executable, std::string_view name,
                                    const char* build_tree_path);

}  // namespace tjc::tools
