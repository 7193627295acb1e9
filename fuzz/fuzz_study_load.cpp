// libFuzzer target: the study YAML loader and validator (batch::load_study_text): the
// YAML parser, the one simulation schema, every run kind's keys, sweeps (every point
// parsed), `reduced:` overrides, the limits estimated up front. The first input byte picks
// the options (reduced, a seed override), the rest is the study file. Nothing is run.
// Refusals (gyroarray::InvalidInput, which io::YamlError is) are fine; any other
// exception, a crash, a hang or a sanitizer report is a finding.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

#include <gyroarray/batch/study.hpp>
#include <gyroarray/core/errors.hpp>

using namespace gyroarray;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::uint8_t sel = data[0];
  const std::string text(reinterpret_cast<const char*>(data + 1), size - 1);
  const bool reduced = (sel & 1) != 0;
  const std::optional<std::uint64_t> seed =
      (sel & 2) ? std::optional<std::uint64_t>(sel >> 2) : std::nullopt;
  try {
    const batch::Study study = batch::load_study_text(text, "fuzz.yaml", seed, reduced);
    (void)batch::config_hash(study.resolved_yaml);
  } catch (const InvalidInput&) {
    // bad input, reported with a message: fine
  }
  return 0;
}
