#include "gpio.hpp"

#include "memory_map.hpp"

namespace airec::board::stm32g474 {
namespace {

// RM0440 §9.4: register offsets of a GPIO port. MODER/OSPEEDR/PUPDR: 2 bits per pin; OTYPER: 1 bit per pin;
// AFRL (pins 0-7) / AFRH (pins 8-15): 4 bits per pin. MODER = 0b10 is alternate function.
constexpr std::uintptr_t kModer = 0x00;
constexpr std::uintptr_t kOtyper = 0x04;
constexpr std::uintptr_t kOspeedr = 0x08;
constexpr std::uintptr_t kPupdr = 0x0C;
constexpr std::uintptr_t kIdr = 0x10;
constexpr std::uintptr_t kAfrl = 0x20;
constexpr std::uintptr_t kAfrh = 0x24;
constexpr std::uint32_t kModeAlternate = 0x2u;

std::uintptr_t afr_of(std::uint8_t pin) {
  return pin < 8u ? kAfrl : kAfrh;
}
std::uint32_t afr_shift(std::uint8_t pin) {
  return 4u * (pin % 8u);
}

void write_field(std::uintptr_t address, std::uint32_t shift, std::uint32_t width_mask, std::uint32_t value) {
  reg32(address) = (reg32(address) & ~(width_mask << shift)) | ((value & width_mask) << shift);
}

std::uint32_t read_field(std::uintptr_t address, std::uint32_t shift, std::uint32_t width_mask) {
  return (reg32(address) >> shift) & width_mask;
}

}  // namespace

void configure_alternate_function(const AlternateFunctionPin& p) {
  const std::uintptr_t b = p.port_base;
  const std::uint32_t two = 2u * p.pin;
  write_field(b + afr_of(p.pin), afr_shift(p.pin), 0xFu, p.function);
  write_field(b + kOtyper, p.pin, 0x1u, static_cast<std::uint32_t>(p.output));
  write_field(b + kOspeedr, two, 0x3u, static_cast<std::uint32_t>(p.speed));
  write_field(b + kPupdr, two, 0x3u, static_cast<std::uint32_t>(p.pull));
  write_field(b + kModer, two, 0x3u, kModeAlternate);
}

bool alternate_function_matches(const AlternateFunctionPin& p) {
  const std::uintptr_t b = p.port_base;
  const std::uint32_t two = 2u * p.pin;
  return read_field(b + kModer, two, 0x3u) == kModeAlternate &&
         read_field(b + afr_of(p.pin), afr_shift(p.pin), 0xFu) == p.function &&
         read_field(b + kOtyper, p.pin, 0x1u) == static_cast<std::uint32_t>(p.output) &&
         read_field(b + kOspeedr, two, 0x3u) == static_cast<std::uint32_t>(p.speed) &&
         read_field(b + kPupdr, two, 0x3u) == static_cast<std::uint32_t>(p.pull);
}

void configure_input(std::uintptr_t port_base, std::uint8_t pin, Pull pull) {
  write_field(port_base + kPupdr, 2u * pin, 0x3u, static_cast<std::uint32_t>(pull));
  write_field(port_base + kModer, 2u * pin, 0x3u, 0x0u);
}

bool input_is_high(std::uintptr_t port_base, std::uint8_t pin) {
  return read_field(port_base + kIdr, pin, 0x1u) != 0u;
}

}  // namespace airec::board::stm32g474
