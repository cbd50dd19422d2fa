// Prints the widest instruction set of lbl's CPU kernels that this CPU (and its operating system)
// runs, as lbl's programs choose it: what lbl_kernel_isas (lblKernels.cmake) builds for
// LBL_ISAS=host beside the baseline.
#include <cstdio>
#include <string>

#include <lbl/core/isa.hpp>

int main() {
    std::puts(std::string(lbl::cpu::token(lbl::cpu::choose_isa(lbl::cpu::x86_isas))).c_str());
}
