#pragma once
// What a tool says where an allocation fails past the memory estimate it checked before the work:
// the sizes it holds, named by the tool once it knows them (a light header: lbl-cloud's parts set
// it without the flags' parser).
#include <string>

namespace lbl::tool {

/// What the run holds that scales with its input ("a 128 x 128 x 128 lattice, 1.2 GB estimated"),
/// set once the tool knows it: named where an allocation fails past the estimate.
inline std::string& memory_context() {
    static std::string context;
    return context;
}

/// The message for an allocation that failed past the memory estimate.
inline std::string out_of_memory_message() {
    const std::string& context = memory_context();
    return "out of memory (an allocation failed" + (context.empty() ? std::string() : " for " + context) +
           ", beyond the estimate checked before the work); give a smaller size or more memory";
}

}  // namespace lbl::tool
