#include "apps/lib/learn/sequence_report.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "apps/lib/atomic_file.h"

namespace st {

SequenceSummary summarise_sequences(const SequenceModel& model) {
  SequenceSummary s;
  s.label = model.label;
  std::vector<std::string> files;
  for (const auto& entry : std::filesystem::directory_iterator(model.dir))
    if (entry.path().extension() == ".json") files.push_back(entry.path().string());
  std::sort(files.begin(), files.end());
  if (files.empty()) throw std::runtime_error(model.dir + ": no sequence metrics (*.json of infer --frames)");
  for (const std::string& path : files) {
    try {
      const nlohmann::json j = nlohmann::json::parse(read_file(path));
      const nlohmann::json& last = j.at("last_frame");
      s.psnr += last.at("psnr").get<double>();
      s.ssim += last.at("ssim").get<double>();
      s.flip += last.at("flip").get<double>();
      s.mse += last.at("mse").get<double>();
      s.last_pair_mse += j.at("last_pair").at("mse").get<double>();
      s.last_pair_flip += j.at("last_pair").at("flip").get<double>();
      s.adjacent_mse += j.at("ours_adjacent_mse").get<double>();
      s.reference_adjacent_mse += j.at("reference_adjacent_mse").get<double>();
      const int frames = int(j.at("frames").size());
      if (s.sequences > 0 && frames != s.frames)
        throw std::runtime_error("a sequence of " + std::to_string(frames) + " frames among sequences of " +
                                 std::to_string(s.frames));
      s.frames = frames;
      ++s.sequences;
    } catch (const nlohmann::json::exception& e) {
      throw std::runtime_error(path + ": not the metrics of a scored infer --frames run (" + e.what() + ")");
    } catch (const std::runtime_error& e) {
      throw std::runtime_error(path + ": " + e.what());
    }
  }
  for (double* v : {&s.psnr, &s.ssim, &s.flip, &s.mse, &s.last_pair_mse, &s.last_pair_flip, &s.adjacent_mse,
                    &s.reference_adjacent_mse})
    *v /= s.sequences;
  return s;
}

std::string sequence_markdown(const std::vector<SequenceSummary>& models, const std::vector<std::string>& ratios) {
  std::string out =
      "| model | sequences | frames | last frame: PSNR (dB) / SSIM / ꟻLIP | last frame MSE | last two outputs: "
      "MSE / ꟻLIP of their difference | consecutive outputs, mean MSE (references) |\n"
      "|---|---|---|---|---|---|---|\n";
  char line[512];
  for (const SequenceSummary& m : models) {
    std::snprintf(line, sizeof line, "| %s | %d | %d | %.2f / %.3f / %.4f | %.6f | %.6f / %.4f | %.6f (%.6f) |\n",
                  m.label.c_str(), m.sequences, m.frames, m.psnr, m.ssim, m.flip, m.mse, m.last_pair_mse,
                  m.last_pair_flip, m.adjacent_mse, m.reference_adjacent_mse);
    out += line;
  }
  auto find = [&](const std::string& label) -> const SequenceSummary& {
    for (const SequenceSummary& m : models)
      if (m.label == label) return m;
    throw std::runtime_error("--ratio: no model labelled '" + label + "'");
  };
  if (!ratios.empty()) out += "\n";
  for (const std::string& r : ratios) {
    const size_t slash = r.find('/');
    if (slash == std::string::npos) throw std::runtime_error("--ratio '" + r + "': expected A/B");
    const SequenceSummary &a = find(r.substr(0, slash)), &b = find(r.substr(slash + 1));
    std::snprintf(line, sizeof line,
                  "- %s / %s: last frame MSE %.0f%%, ꟻLIP %.0f%%; last two outputs' difference MSE %.0f%%, "
                  "ꟻLIP %.0f%%; consecutive outputs %.0f%%\n",
                  a.label.c_str(), b.label.c_str(), 100 * a.mse / b.mse, 100 * a.flip / b.flip,
                  100 * a.last_pair_mse / b.last_pair_mse, 100 * a.last_pair_flip / b.last_pair_flip,
                  100 * a.adjacent_mse / b.adjacent_mse);
    out += line;
  }
  return out;
}

}  // namespace st
