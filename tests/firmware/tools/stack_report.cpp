// Worst-case stack of a firmware image, from the compiler's own figures along the linked image's call graph.
//
//   airec_fw_stack_report --elf X.elf --ci-dir DIR --objdump arm-none-eabi-objdump --budget BYTES [--reserve
//   BYTES]
//                         [--function MANGLED_SUBSTRING]   (also print the deepest path from those functions)
//
// Frames: GCC's -fstack-usage figure of every function we compiled (the .ci files of -fcallgraph-info=su
// carry it with the mangled name); for library code (newlib, libgcc), which has no .su, the sum of every push
// / vpush / sub sp in its disassembly. Calls: the .ci edges plus every bl / b to a function's first
// instruction in the disassembly (asm and tail calls included; a tail call counted as a call over-estimates,
// safely). Indirect calls are an error except Reset_Handler's calls through .init_array / .preinit_array,
// which are resolved from those sections. Recursion and dynamically sized frames are errors.
//
// Worst case = the deepest path from Reset_Handler (thread mode)
//            + for each exception priority level that can preempt it: the exception frame (26 words with the
//            FPU
//              context, plus 4 bytes of alignment) + that level's deepest handler path.
// On this board the levels are SysTick with the UART1 host-link interrupts (all at the lowest priority, 0xFF)
// and the fixed-priority faults / NMI above it.
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace {

struct Function {
  std::uint32_t address = 0;
  std::optional<std::uint32_t> ci_frame;   // from the compiler
  std::optional<std::uint32_t> asm_frame;  // from the prologue
  bool dynamic_frame = false;              // the compiler said "dynamic" (unbounded)
  bool indirect_call = false;
  std::set<std::string> callees;
};

struct Analysis {
  std::map<std::string, Function> functions;  // by assembler (mangled) name
  std::map<std::uint32_t, std::string> by_address;
  std::vector<std::string> errors;
};

std::string run(const std::string& command) {
  std::string out;
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return out;
  char buf[4096];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, pipe)) > 0) out.append(buf, n);
  if (pclose(pipe) != 0) out.clear();
  return out;
}

std::string demangle(const std::string& name, const std::string& cxxfilt) {
  const std::string out = run(cxxfilt + " '" + name + "'");
  return out.empty() ? name : out.substr(0, out.find('\n'));
}

std::uint32_t count_registers(const std::string& list) {
  // "{r4, r5, lr}" or "{s16-s21}" / "{d8-d9}" (vpush: the caller multiplies by the register size).
  std::uint32_t n = 0;
  std::stringstream ss(list);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const auto dash = item.find('-');
    if (dash == std::string::npos) {
      ++n;
      continue;
    }
    const auto digits = [](const std::string& s) {
      std::string d;
      for (char c : s)
        if (c >= '0' && c <= '9') d += c;
      return d.empty() ? 0 : std::stoi(d);
    };
    n += static_cast<std::uint32_t>(digits(item.substr(dash + 1)) - digits(item.substr(0, dash)) + 1);
  }
  return n;
}

void read_disassembly(const std::string& objdump, const std::string& elf, Analysis& a) {
  const std::string text = run(objdump + " -d --no-show-raw-insn '" + elf + "'");
  if (text.empty()) {
    a.errors.push_back("could not disassemble " + elf);
    return;
  }
  const std::regex label(R"re(^([0-9a-f]+) <([^>]+)>:$)re");
  const std::regex insn(R"re(^\s*([0-9a-f]+):\s+(\S+)\s*(.*)$)re");
  const std::regex branch_target(R"re(^[0-9a-f]+ <([^>+]+)>$)re");
  std::string current;
  std::uint32_t frame = 0;
  std::istringstream lines(text);
  std::string line;
  std::smatch m;
  while (std::getline(lines, line)) {
    if (std::regex_match(line, m, label)) {
      current = m[2];
      Function& f = a.functions[current];
      f.address = static_cast<std::uint32_t>(std::stoul(m[1], nullptr, 16));
      a.by_address[f.address] = current;
      frame = 0;
      f.asm_frame = 0;
      continue;
    }
    if (current.empty() || !std::regex_match(line, m, insn)) continue;
    Function& f = a.functions[current];
    const std::string op = m[2];
    std::string args = m[3];
    if (const auto semi = args.find(';'); semi != std::string::npos) args = args.substr(0, semi);
    while (!args.empty() && (args.back() == ' ' || args.back() == '\t')) args.pop_back();
    // Every instruction that lowers sp counts, wherever it is (shrink-wrapped prologues sit after an
    // early-exit branch); the epilogue's releases are not subtracted. An over-estimate when two paths push,
    // never an under-estimate for compiled code.
    const auto brace = args.find('{');
    if ((op == "push" || op == "push.w" || (op == "stmdb" && args.rfind("sp!", 0) == 0)) &&
        brace != std::string::npos) {
      frame += 4 * count_registers(args.substr(brace + 1, args.find('}') - brace - 1));
    } else if (op == "vpush" && brace != std::string::npos) {
      const std::string regs = args.substr(brace + 1, args.find('}') - brace - 1);
      frame += (regs[0] == 'd' ? 8 : 4) * count_registers(regs);
    } else if (op == "str.w" && args.find("[sp, #-4]!") != std::string::npos) {
      frame += 4;
    } else if ((op == "sub" || op == "sub.w" || op == "subw") && args.rfind("sp,", 0) == 0) {
      const auto hash = args.rfind('#');
      if (hash == std::string::npos) {
        f.dynamic_frame = true;  // sub sp, rN
      } else {
        frame += static_cast<std::uint32_t>(std::stoul(args.substr(hash + 1), nullptr, 0));
      }
    }
    f.asm_frame = frame;
    if (op == "blx" || (op == "bx" && args != "lr")) {
      f.indirect_call = true;
    } else if (op[0] == 'b' && op != "bx" && op != "bic" && op != "bics" && op != "bfi" && op != "bfc" &&
               std::regex_match(args, m, branch_target)) {
      const std::string target = m[1];
      if (target != current) f.callees.insert(target);
    }
  }
}

// .ci titles of functions that are local to their translation unit or COMDAT carry a "file:" prefix; the
// assembler name after it is what the disassembly shows (mangled names contain no ':').
std::string symbol_of(const std::string& title) {
  const auto colon = title.rfind(':');
  return colon == std::string::npos ? title : title.substr(colon + 1);
}

void read_callgraph_files(const std::string& dir, Analysis& a) {
  const std::regex node(R"re(node: \{ title: "([^"]+)" label: "(.*)" ?(shape|\}))re");
  const std::regex bytes(R"re(\\n([0-9]+) bytes \(([a-z,]+)\))re");
  const std::regex edge(R"re(edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)")re");
  int files = 0;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(dir)) {
    if (entry.path().extension() != ".ci") continue;
    ++files;
    std::ifstream in(entry.path());
    std::string line;
    std::smatch m;
    while (std::getline(in, line)) {
      if (std::regex_search(line, m, edge)) {
        const std::string from = symbol_of(m[1]), to = symbol_of(m[2]);
        if (to == "__indirect_call") {
          a.functions[from].indirect_call = true;
        } else {
          a.functions[from].callees.insert(to);
        }
      } else if (std::regex_search(line, m, node)) {
        const std::string title = symbol_of(m[1]);
        const std::string label = m[2];
        std::smatch b;
        if (!std::regex_search(label, b, bytes)) continue;  // an external declaration: no figure here
        Function& f = a.functions[title];
        const auto n = static_cast<std::uint32_t>(std::stoul(b[1]));
        f.ci_frame = std::max(f.ci_frame.value_or(0), n);
        const std::string kind = b[2];
        if (kind.find("dynamic") != std::string::npos && kind.find("bounded") == std::string::npos)
          f.dynamic_frame = true;
      }
    }
  }
  if (files == 0) a.errors.push_back("no .ci files under " + dir + " (built without -fcallgraph-info=su?)re");
}

// Little-endian words of a section, from objdump -s.
std::vector<std::uint32_t> section_words(const std::string& objdump, const std::string& elf,
                                         const std::string& section) {
  std::vector<std::uint32_t> words;
  const std::string text = run(objdump + " -s -j " + section + " '" + elf + "'");
  std::istringstream lines(text);
  std::string line;
  const std::regex row(R"re(^ ([0-9a-f]+) ((?:[0-9a-f]{1,8} ?){1,4}) )re");
  std::smatch m;
  while (std::getline(lines, line)) {
    if (!std::regex_search(line, m, row)) continue;
    std::istringstream hex(m[2].str());
    std::string w;
    while (hex >> w) {
      if (w.size() != 8) continue;
      std::uint32_t v = 0;
      for (int i = 3; i >= 0; --i)
        v = (v << 8) | static_cast<std::uint32_t>(std::stoul(w.substr(2 * i, 2), nullptr, 16));
      words.push_back(v);
    }
  }
  return words;
}

struct PathResult {
  std::uint32_t bytes = 0;
  std::vector<std::string> path;
};

std::uint32_t frame_of(const Function& f) {
  return f.ci_frame ? *f.ci_frame : f.asm_frame.value_or(0);
}

PathResult deepest(const std::string& name, Analysis& a, std::map<std::string, PathResult>& memo,
                   std::vector<std::string>& stack) {
  if (const auto it = memo.find(name); it != memo.end()) return it->second;
  if (std::find(stack.begin(), stack.end(), name) != stack.end()) {
    std::string cycle;
    for (const auto& s : stack) cycle += s + " -> ";
    a.errors.push_back("recursion (unbounded stack): " + cycle + name);
    return {};
  }
  const auto fit = a.functions.find(name);
  if (fit == a.functions.end()) {
    a.errors.push_back("called but not in the image: " + name);
    return {};
  }
  const Function& f = fit->second;
  if (f.dynamic_frame) a.errors.push_back("dynamically sized stack frame: " + name);
  stack.push_back(name);
  PathResult best;
  for (const std::string& callee : f.callees) {
    if (a.functions.count(callee) == 0) continue;  // .ci edge to a function the linker dropped or never had
    PathResult r = deepest(callee, a, memo, stack);
    if (r.bytes > best.bytes || best.path.empty()) best = r;
  }
  stack.pop_back();
  PathResult out;
  out.bytes = frame_of(f) + best.bytes;
  out.path.push_back(name);
  out.path.insert(out.path.end(), best.path.begin(), best.path.end());
  memo[name] = out;
  return out;
}

void print_path(const char* title, const PathResult& r, const Analysis& a, const std::string& cxxfilt) {
  std::cout << title << ": " << r.bytes << " bytes\n";
  for (const std::string& n : r.path) {
    const Function& f = a.functions.at(n);
    std::cout << "    " << frame_of(f) << "\t" << (f.ci_frame ? "su " : "asm") << "  "
              << demangle(n, cxxfilt).substr(0, 110) << "\n";
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::string elf, ci_dir, objdump = "arm-none-eabi-objdump";
  std::uint32_t budget = 0, reserve = 0;
  std::vector<std::string> extra_roots;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i], v = argv[i + 1];
    if (k == "--elf")
      elf = v;
    else if (k == "--ci-dir")
      ci_dir = v;
    else if (k == "--objdump")
      objdump = v;
    else if (k == "--budget")
      budget = static_cast<std::uint32_t>(std::stoul(v));
    else if (k == "--reserve")
      reserve = static_cast<std::uint32_t>(std::stoul(v));
    else if (k == "--function")
      extra_roots.push_back(v);
  }
  if (elf.empty() || ci_dir.empty() || budget == 0) {
    std::cerr << "usage: " << argv[0]
              << " --elf X.elf --ci-dir DIR --budget BYTES [--reserve BYTES] [--objdump P]\n";
    return 2;
  }
  std::string cxxfilt = objdump;
  if (const auto p = cxxfilt.rfind("objdump"); p != std::string::npos) cxxfilt.replace(p, 7, "c++filt");

  Analysis a;
  read_disassembly(objdump, elf, a);
  read_callgraph_files(ci_dir, a);
  // Functions only in the .ci files were inlined everywhere or dropped by --gc-sections: not in the image.
  for (auto it = a.functions.begin(); it != a.functions.end();) {
    it = a.by_address.count(it->second.address) && a.by_address.at(it->second.address) == it->first
             ? std::next(it)
             : a.functions.erase(it);
  }
  int mismatches = 0, asm_only = 0;
  for (const auto& [name, f] : a.functions) {
    if (f.ci_frame && f.asm_frame && *f.ci_frame != *f.asm_frame) ++mismatches;
    if (!f.ci_frame) ++asm_only;
  }

  // Resolve the startup code's calls through the constructor tables.
  auto resolve = [&](std::uint32_t address) -> std::string {
    const auto it = a.by_address.find(address & ~1u);
    return it == a.by_address.end() ? std::string() : it->second;
  };
  if (a.functions.count("Reset_Handler") == 0) {
    std::cerr << "no Reset_Handler in " << elf << "\n";
    return 2;
  }
  for (const char* section : {".init_array", ".preinit_array"}) {
    for (std::uint32_t w : section_words(objdump, elf, section)) {
      const std::string target = resolve(w);
      if (target.empty())
        a.errors.push_back(std::string("unresolved entry in ") + section);
      else
        a.functions["Reset_Handler"].callees.insert(target);
    }
  }
  a.functions["Reset_Handler"].indirect_call = false;  // resolved above
  // The vector table: entry 1 is Reset_Handler, 2 NMI, 3 HardFault, 4-14 other system handlers, 15 SysTick,
  // 16+ IRQs.
  const std::vector<std::uint32_t> vectors = section_words(objdump, elf, ".isr_vector");
  std::set<std::string> fault_handlers, systick_handlers;
  for (std::size_t i = 2; i < vectors.size(); ++i) {
    if (vectors[i] == 0) continue;
    const std::string h = resolve(vectors[i]);
    if (h.empty()) {
      a.errors.push_back("vector " + std::to_string(i) + " points at no function");
      continue;
    }
    // SysTick and every enabled IRQ run at the lowest priority (0xFF), so they never preempt each other: one
    // level, its deepest handler. An IRQ vector left at Default_Handler is never enabled; that handler is
    // counted with the faults, whose level it shares if it ever runs.
    const bool lowest_level = i == 15 || (i >= 16 && h != "Default_Handler");
    (lowest_level ? systick_handlers : fault_handlers).insert(h);
  }

  std::map<std::string, PathResult> memo;
  std::vector<std::string> stack;
  const PathResult thread = deepest("Reset_Handler", a, memo, stack);
  PathResult systick, fault;
  for (const auto& h : systick_handlers) {
    const PathResult r = deepest(h, a, memo, stack);
    if (r.bytes >= systick.bytes) systick = r;
  }
  for (const auto& h : fault_handlers) {
    const PathResult r = deepest(h, a, memo, stack);
    if (r.bytes >= fault.bytes) fault = r;
  }
  // Any indirect call left in reachable code makes the bound unsound.
  std::set<std::string> reachable;
  for (const auto& [name, r] : memo) reachable.insert(r.path.begin(), r.path.end());
  for (const auto& [name, f] : a.functions)
    if (f.indirect_call && memo.count(name)) a.errors.push_back("indirect call (unbounded): " + name);

  constexpr std::uint32_t kExceptionFrame =
      26 * 4 + 4;  // FPU context (lazy stacking reserves it) + alignment
  const std::uint32_t total = thread.bytes + kExceptionFrame + systick.bytes + kExceptionFrame + fault.bytes;

  std::cout << "functions in the image: " << a.functions.size() << " (" << asm_only
            << " library functions framed from their prologue; " << mismatches
            << " where the prologue and the compiler disagree)\n";
  print_path("deepest thread-mode path (Reset_Handler)", thread, a, cxxfilt);
  print_path("deepest SysTick / IRQ path", systick, a, cxxfilt);
  print_path("deepest fault/NMI path", fault, a, cxxfilt);
  for (const std::string& pattern : extra_roots) {
    for (const auto& [name, f] : a.functions) {
      if (name.find(pattern) == std::string::npos) continue;
      print_path(("deepest path from " + demangle(name, cxxfilt).substr(0, 60) + "...").c_str(),
                 deepest(name, a, memo, stack), a, cxxfilt);
    }
  }
  std::cout << "exception frames: 2 x " << kExceptionFrame << " bytes\n";
  std::cout << "worst-case stack: " << total << " bytes (budget " << budget << " bytes";
  if (reserve) std::cout << ", linker reserve " << reserve << " bytes";
  std::cout << ")\n";
  for (const auto& e : a.errors) std::cout << "ERROR " << e << "\n";
  const bool ok = a.errors.empty() && total <= budget && (reserve == 0 || total <= reserve);
  std::cout << (ok ? "STACK CHECK OK" : "STACK CHECK FAIL") << "\n";
  return ok ? 0 : 1;
}
