// GPIO pins in alternate-function mode (RM0440 §9.4: MODER, OTYPER, OSPEEDR, PUPDR, AFRL/AFRH). The board's
// pinout, with the reasons for each choice, is in board.hpp.
#pragma once

#include <cstdint>

namespace airec::board::stm32g474 {

enum class OutputType : std::uint8_t { kPushPull = 0, kOpenDrain = 1 };               // OTYPER
enum class Pull : std::uint8_t { kNone = 0, kUp = 1, kDown = 2 };                     // PUPDR
enum class Speed : std::uint8_t { kLow = 0, kMedium = 1, kHigh = 2, kVeryHigh = 3 };  // OSPEEDR

struct AlternateFunctionPin {
  std::uintptr_t port_base;  // kGpioABase, ...
  std::uint8_t pin;          // 0..15
  std::uint8_t function;     // AF0..AF15, from the datasheet's alternate function table (DS12288)
  OutputType output;
  Pull pull;
  Speed speed;
};

// Selects the alternate function before switching the pin to it, so the pin never drives the wrong signal.
void configure_alternate_function(const AlternateFunctionPin& p);

// The pin's configuration as read back from the registers equals `p` (for board_init's self-check).
bool alternate_function_matches(const AlternateFunctionPin& p);

// A plain input with its pull resistor (MODER = 00, PUPDR), and its level (IDR, RM0440 §9.4.5).
void configure_input(std::uintptr_t port_base, std::uint8_t pin, Pull pull);
bool input_is_high(std::uintptr_t port_base, std::uint8_t pin);

}  // namespace airec::board::stm32g474
