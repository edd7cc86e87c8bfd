// texgen: writes the shader suite's generated textures (apps/lib/image/texture_gen.h).
//   texgen [--out DIR] [--only committed|built] [--list]      default DIR: shaders/textures
// The build runs `texgen --only built` to make the large textures that are not committed.
#include <cstdio>
#include <exception>
#include <filesystem>
#include <map>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>

#include "apps/lib/cli.h"
#include "apps/lib/image/texture_gen.h"

int main(int argc, char** argv) {
  CLI::App app{"texgen: write the shader suite's deterministic textures"};
  std::string out_dir = "shaders/textures";
  std::optional<st::TextureStorage> only;
  bool list = false;
  app.add_option("--out", out_dir, "output folder");
  app.add_option("--only", only, "write only the committed textures or only those the build makes")
      ->transform(CLI::CheckedTransformer(
          std::map<std::string, st::TextureStorage>{{"committed", st::TextureStorage::Committed},
                                                    {"built", st::TextureStorage::Built}}));
  app.add_flag("--list", list, "print the textures and what they are, write nothing");
  if (const auto code = st::parse_command_line(app, argc, argv)) return *code;
  return st::run_command("texgen", [&] {
    for (const st::TextureRecipe& recipe : st::suite_texture_recipes()) {
      if (only && recipe.storage != *only) continue;
      if (list) {
        std::printf("%-20s %-9s %s\n", recipe.file.c_str(),
                    recipe.storage == st::TextureStorage::Built ? "built" : "committed", recipe.description.c_str());
        continue;
      }
      std::filesystem::create_directories(out_dir);
      const std::string path = out_dir + "/" + recipe.file;
      const st::TextureImage image = recipe.generate();
      st::write_png(path, image);
      std::printf("wrote %s (%dx%d, %d channel%s)\n", path.c_str(), image.width, image.height, image.channels,
                  image.channels == 1 ? "" : "s");
    }
    return 0;
  });
}
