# Project-wide compiler settings. Warnings are an interface target so that only our own code gets -Werror,
# never the Debian-packaged libraries' headers (included as system headers).
add_library(airec_warnings INTERFACE)
target_compile_options(airec_warnings INTERFACE -Wall -Wextra -Werror -Wdouble-promotion -Wshadow
                                                 -Wnon-virtual-dtor)
# GCC 12 reports -Wrestrict false positives inside std::string at -O3 (GCC bug 105329, 2026-12-12): not ours.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(airec_warnings INTERFACE -Wno-restrict)
endif()

# The portable core's rules: what the MCU build enforces, enforced on the host too.
add_library(airec_embedded_rules INTERFACE)
target_compile_options(airec_embedded_rules INTERFACE -fno-exceptions -fno-rtti)
target_compile_definitions(airec_embedded_rules INTERFACE EIGEN_NO_MALLOC EIGEN_MPL2_ONLY)

# Under ASan, Eigen's headers switch to their own aligned allocator (Memory.h: __SANITIZE_ADDRESS__), while
# Debian's libceres was built with the plain one: a matrix allocated by an Eigen template instantiated here and
# freed by the same template inside libceres is a bad free (2026-12-22, ceres::Covariance's SVD). glibc's and
# ASan's malloc are 16-byte aligned, what Eigen needs on x86-64 without AVX, so the sanitized builds use the
# plain allocator too, as every unsanitized build does.
if(AIREC_SANITIZE OR AIREC_LIBFUZZER)
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()

if(AIREC_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# The libFuzzer build instruments everything it compiles for coverage and with ASan + UBSan.
if(AIREC_LIBFUZZER)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
