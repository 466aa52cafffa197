// libFuzzer target: the MCAP reader (record::parse_mcap, what `vsearch replay` checks a file
// with, and record::recover_mcap, what it falls back to for a file whose recorder was killed).
// A refusal (McapError with its offset) is fine; a crash, a sanitizer report or a hang is a bug.
// Seeds: tests/fuzz/corpus/fuzz_mcap (small recordings, plain and zstd, whole and cut).
#include "vsearch/record/mcap.hpp"

#include <cstdint>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    (void)vsearch::record::parse_mcap(data, size);
  } catch (const vsearch::record::McapError&) {
  }
  try {
    (void)vsearch::record::recover_mcap(data, size);
  } catch (const vsearch::record::McapError&) {
  }
  return 0;
}
