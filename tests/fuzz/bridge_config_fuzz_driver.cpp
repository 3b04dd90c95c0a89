// A main() for bridge_config_fuzz.cpp without libFuzzer: the shipped example config/bridge.toml, mutated the
// ways a hand-edited file goes wrong (a value replaced by an odd one, a line dropped, duplicated or moved,
// bytes changed, the file cut short), plus pure noise. Arguments: [inputs (default 4000)].
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

int main(int argc, char** argv) {
  const long inputs = argc > 1 ? std::strtol(argv[1], nullptr, 10) : 4000;
  std::ifstream in(AIREC_MODELS_DIR "/../config/bridge.toml");
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  if (lines.size() < 100) {
    std::fprintf(stderr, "bridge_config_fuzz: cannot read config/bridge.toml\n");
    return 1;
  }
  std::uint64_t x = 88172645463325252ull;
  auto next = [&x] {
    x ^= x << 13;
    x ^= x >> 7;
    x ^= x << 17;
    return x;
  };
  // Values that sit on the edges the parser must handle: limits, non-finite, huge, wrong type, empty.
  const char* const odd_values[] = {"0",
                                    "-1",
                                    "1e309",
                                    "nan",
                                    "-inf",
                                    "99999999999999999999",
                                    "-9223372036854775808",
                                    "\"x\"",
                                    "\"\"",
                                    "true",
                                    "[]",
                                    "{}",
                                    "[1, 2]",
                                    "0.1",
                                    "2540",
                                    "253",
                                    "\"gripper\"",
                                    "1979-05-27",
                                    "0x7f",
                                    "1_000",
                                    "'/dev/ttyUSB0'",
                                    "= 1",
                                    ""};
  for (long i = 0; i < inputs; ++i) {
    std::vector<std::string> doc = lines;
    const int mutations = 1 + static_cast<int>(next() % 3);
    for (int m = 0; m < mutations; ++m) {
      std::string& line = doc[next() % doc.size()];
      switch (next() % 6) {
        case 0:  // a value replaced
          if (const auto eq = line.find(" = "); eq != std::string::npos)
            line = line.substr(0, eq + 3) + odd_values[next() % std::size(odd_values)];
          break;
        case 1:  // a line dropped
          line.clear();
          break;
        case 2:  // a line duplicated (a key or a table defined twice)
          doc.push_back(line);
          break;
        case 3:  // a line moved elsewhere (a key under the wrong table)
          std::swap(line, doc[next() % doc.size()]);
          break;
        case 4:  // a byte changed
          if (!line.empty()) line[next() % line.size()] = static_cast<char>(next());
          break;
        default:  // a key renamed by one character
          if (const auto eq = line.find(" = "); eq != std::string::npos && eq > 0)
            line[next() % eq] = static_cast<char>('a' + next() % 26);
          break;
      }
    }
    std::string text;
    for (const auto& line : doc) text += line + "\n";
    if (next() % 16 == 0) text.resize(next() % text.size());  // cut short
    if (next() % 32 == 0)
      for (auto& c : text) c = static_cast<char>(next());  // noise
    LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(text.data()), text.size());
  }
  std::printf("bridge_config_fuzz: %ld inputs, all invariants held\n", inputs);
  return 0;
}
