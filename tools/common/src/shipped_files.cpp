#include "tool_common/shipped_files.hpp"

#include <filesystem>
#include <system_error>

namespace tjc::tools {

std::string shipped_plot_script_for(const std::string& executable, std::string_view name,
                                    const char* build_tree_path) {
  namespace fs = std::filesystem;
  if (!executable.empty()) {
    const fs::path installed =
        fs::path(executable).parent_path() / TJC_SHIPPED_PLOT_DIR / fs::path(name);
    std::error_code ec;
    if (fs::is_regular_file(installed, ec)) return installed.lexically_normal().string();
  }
  return build_tree_path;
}

std::string shipped_plot_script(std::string_view name, const char* build_tree_path) {
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  return shipped_plot_script_for(ec ? std::string() : exe.string(), name, build_tree_path);
}

}  // namespace tjc::tools
