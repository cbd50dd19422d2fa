# lbl_add_kernels(<name> [BACKENDS cpu gl] [KERNELS id...] [LINK target...] [DISPATCH | NO_DISPATCH]
#                 [FILES n])
#
# A static library <name> of scene kernels, spread over FILES translation units
# of each kind (default LBL_KERNEL_FILES, or where that is 0 this machine's cores
# shared among the kinds: the baseline's and one per wider instruction set), each
# collision on a lattice in one of them with its kernels of every backend given
# (so they compile in parallel, each only once, sharing the collision's own
# code), and the function
#   lbl::scene::KernelTable lbl::kernels::<name>()      (<name> as a C identifier)
# declared in the generated header <lbl/kernels/<name>.hpp>, which lists them
# for scene::light_scene. A kernel id is the kernel_id() of its key, e.g.
# cpu-d3q19-physical_isotropic-norest-masked; by default every kernel of the
# BACKENDS given (default: cpu) that include/lbl/scene/kernel_list.inc lists.
# GL kernels need the lbl::gl target. LINK adds targets to link (e.g. compile
# options of the calling project).
#
# DISPATCH (the default where LBL_KERNEL_DISPATCH is true, x86-64 only) builds
# each CPU kernel's stepper once per instruction set of LBL_KERNEL_ISAS (default:
# all of SSE2, AVX2 + FMA and AVX-512; lbl_kernel_isas resolves "host" or "all"),
# in files of their own (lbl_isa_library), and the kernels run the widest the CPU
# has (core/isa.hpp); without it the steppers take the library's own flags.
set(LBL_KERNEL_LIST "${CMAKE_CURRENT_LIST_DIR}/../include/lbl/scene/kernel_list.inc"
    CACHE FILEPATH "The list of lbl's scene kernels (kernel_list.inc)")
set(LBL_KERNEL_FILES 0 CACHE STRING "Translation units of each kind that lbl_add_kernels spreads the kernels over (0: this machine's cores shared among the kinds)")

# The compile flags of each instruction set of a dispatching build.
set(LBL_ISA_FLAGS_sse2 -march=x86-64)
set(LBL_ISA_FLAGS_avx2 -march=x86-64-v3)
# GCC 12's own avx512fintrin.h initialises its undefined vectors from themselves, which
# -W(maybe-)uninitialized reports in every file that inlines xsimd's AVX-512 exp (the code itself is
# built with the warning for the other two sets).
set(LBL_ISA_FLAGS_avx512 -march=x86-64-v4 $<$<CXX_COMPILER_ID:GNU>:-Wno-uninitialized> $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
set(LBL_ALL_ISAS avx512 avx2 sse2)  # widest first, as lbl::cpu::x86_isas
set(_LBL_LOCALIZE_SCRIPT "${CMAKE_CURRENT_LIST_DIR}/lblLocalizeObject.cmake")
set(_LBL_HOST_ISA_SOURCE "${CMAKE_CURRENT_LIST_DIR}/lblHostIsa.cpp")

# lbl_kernel_isas(<out> <spec>): the instruction sets a dispatching build compiles its CPU kernels
# for, widest first. <spec> is "host" (the widest this machine runs, and SSE2, the baseline every
# x86-64 CPU runs), "all" (every set: a binary for any x86-64 CPU at its best) or a list of sets
# ("avx2,sse2"); SSE2 is always among them. Cross-compiling, "host" means "all".
function(lbl_kernel_isas out spec)
    string(REPLACE "," ";" wanted "${spec}")
    if(wanted STREQUAL "all")
        set(wanted ${LBL_ALL_ISAS})
    elseif(wanted STREQUAL "host")
        if(CMAKE_CROSSCOMPILING)
            set(wanted ${LBL_ALL_ISAS})
        else()
            if(NOT DEFINED LBL_HOST_ISA)
                # The headers beside this file: the source tree's, or an installed package's.
                find_path(LBL_ISA_HEADER_DIR lbl/core/isa.hpp NO_DEFAULT_PATH
                    PATHS "${CMAKE_CURRENT_FUNCTION_LIST_DIR}/../include" "${CMAKE_CURRENT_FUNCTION_LIST_DIR}/../../../include")
                try_run(run_status compile_ok "${CMAKE_BINARY_DIR}/lbl_host_isa" "${_LBL_HOST_ISA_SOURCE}"
                    CMAKE_FLAGS "-DINCLUDE_DIRECTORIES=${LBL_ISA_HEADER_DIR}" CXX_STANDARD 20
                    COMPILE_OUTPUT_VARIABLE compile_output RUN_OUTPUT_VARIABLE widest)
                string(STRIP "${widest}" widest)
                if(NOT compile_ok OR NOT run_status EQUAL 0 OR NOT widest IN_LIST LBL_ALL_ISAS)
                    message(FATAL_ERROR "lbl_kernel_isas: could not tell this machine's instruction sets "
                        "(set LBL_ISAS=all or a list such as avx2,sse2): ${compile_output}")
                endif()
                set(LBL_HOST_ISA "${widest}" CACHE INTERNAL "The widest instruction set this machine runs")
            endif()
            set(wanted ${LBL_HOST_ISA})
        endif()
    endif()
    foreach(isa IN LISTS wanted)
        if(NOT isa IN_LIST LBL_ALL_ISAS)
            message(FATAL_ERROR "LBL_ISAS=${spec}: '${isa}' is no instruction set; expected host, all, "
                "or a list of ${LBL_ALL_ISAS}")
        endif()
    endforeach()
    set(isas "")
    foreach(isa IN LISTS LBL_ALL_ISAS)
        if(isa IN_LIST wanted OR isa STREQUAL "sse2")
            list(APPEND isas ${isa})
        endif()
    endforeach()
    set(${out} "${isas}" PARENT_SCOPE)
endfunction()

# lbl_isa_library(<name> ISA <sse2|avx2|avx512> KEEP <regex> SOURCES file... [LINK target...]
#                 [PRECOMPILE header...] [ALLOW_STARTUP])
#
# A static library <name> of SOURCES compiled for one instruction set, for a target to link:
# its archive holds one object in which only the symbols whose mangled names match KEEP stay
# global (lblLocalizeObject.cmake), so whatever else those files compile (inline functions,
# templates shared with the rest of the program) keeps its wide instructions to itself, and one
# binary can hold code for CPUs that the rest of it must still run on. Code that runs before
# main (a namespace-scope object with a constructor) would run on every CPU, so it fails the
# build unless ALLOW_STARTUP says what there is of it is known to be plain. (A library, made
# after its archive is written, rather than a generated object among a target's sources: with
# that, every file of each target linking it waits for it, in Ninja's order-only dependencies.)
function(lbl_isa_library name)
    cmake_parse_arguments(PARSE_ARGV 1 arg "ALLOW_STARTUP" "ISA;KEEP" "SOURCES;LINK;PRECOMPILE")
    if(NOT DEFINED LBL_ISA_FLAGS_${arg_ISA})
        message(FATAL_ERROR "lbl_isa_library(${name}): ISA ${arg_ISA}: expected one of ${LBL_ALL_ISAS}")
    endif()
    # GNU ld for the relocatable link (lld has no --force-group-allocation), whichever linker
    # the compiler uses.
    find_program(LBL_RELOCATABLE_LINKER NAMES ld.bfd ld DOC "GNU ld, for lbl_isa_library's relocatable links")
    foreach(tool LBL_RELOCATABLE_LINKER CMAKE_NM CMAKE_OBJCOPY CMAKE_AR)
        if(NOT ${tool})
            message(FATAL_ERROR "lbl_isa_library(${name}): no ${tool} found (GNU binutils)")
        endif()
    endforeach()
    add_library(${name} STATIC ${arg_SOURCES})
    target_link_libraries(${name} PRIVATE lbl::lbl ${arg_LINK})
    # GCC emits the inline variables and function statics of templates as "unique" symbols,
    # which objcopy keeps global: -fno-gnu-unique makes them weak, and so local here.
    target_compile_options(${name} PRIVATE ${LBL_ISA_FLAGS_${arg_ISA}} $<$<CXX_COMPILER_ID:GNU>:-fno-gnu-unique>)
    if(arg_PRECOMPILE)
        target_precompile_headers(${name} PRIVATE ${arg_PRECOMPILE})
    endif()
    add_custom_command(TARGET ${name} POST_BUILD
        COMMAND "${CMAKE_COMMAND}" "-DLINKER=${LBL_RELOCATABLE_LINKER}" "-DNM=${CMAKE_NM}" "-DOBJCOPY=${CMAKE_OBJCOPY}"
                "-DAR=${CMAKE_AR}" "-DINPUTS=$<JOIN:$<TARGET_OBJECTS:${name}>,|>" "-DKEEP=${arg_KEEP}"
                "-DOUTPUT=${CMAKE_CURRENT_BINARY_DIR}/${name}.o" "-DARCHIVE=$<TARGET_FILE:${name}>"
                "-DALLOW_STARTUP=${arg_ALLOW_STARTUP}" -P "${_LBL_LOCALIZE_SCRIPT}"
        COMMENT "Localizing ${name} (${arg_ISA}): its entry points alone global"
        VERBATIM)
endfunction()

# Every id kernel_list.inc lists, into <out>.
function(lbl_kernel_ids out)
    if(NOT EXISTS "${LBL_KERNEL_LIST}")
        message(FATAL_ERROR "lbl_add_kernels: the kernel list ${LBL_KERNEL_LIST} does not exist")
    endif()
    file(STRINGS "${LBL_KERNEL_LIST}" lines REGEX "^LBL_KERNEL\\(")
    set(ids "")
    foreach(line IN LISTS lines)
        string(REGEX REPLACE "^LBL_KERNEL\\(([^)]*)\\).*$" "\\1" fields "${line}")
        string(REPLACE " " "" fields "${fields}")
        string(REPLACE "," "-" id "${fields}")
        list(APPEND ids "${id}")
    endforeach()
    set(${out} "${ids}" PARENT_SCOPE)
endfunction()

# lbl_eigenvalues: Eigen's eigensolver (lbl/core/eigen.hpp) compiled once; whatever links it
# declares them extern instead of compiling them again (tens of seconds a file).
function(lbl_eigenvalues_library)
    if(TARGET lbl_eigenvalues)
        return()
    endif()
    set(source "${CMAKE_CURRENT_BINARY_DIR}/lbl_eigenvalues/eigenvalues.cpp")
    file(CONFIGURE OUTPUT "${source}" CONTENT
"// Generated by lbl_add_kernels: Eigen's eigensolvers, once for everything that links lbl_eigenvalues.
#include <lbl/core/eigen.hpp>

LBL_EIGENVALUES()
" @ONLY)
    add_library(lbl_eigenvalues STATIC "${source}")
    target_link_libraries(lbl_eigenvalues PUBLIC lbl::lbl)
    target_compile_definitions(lbl_eigenvalues INTERFACE LBL_EIGENVALUES_EXTERN)
endfunction()

function(lbl_add_kernels name)
    cmake_parse_arguments(PARSE_ARGV 1 arg "DISPATCH;NO_DISPATCH" "FILES" "BACKENDS;KERNELS;LINK")
    if(arg_UNPARSED_ARGUMENTS)
        message(FATAL_ERROR "lbl_add_kernels(${name}): unknown arguments ${arg_UNPARSED_ARGUMENTS}")
    endif()
    lbl_kernel_ids(known)
    if(NOT arg_BACKENDS)
        set(arg_BACKENDS cpu)
    endif()
    if(NOT arg_KERNELS)
        foreach(id IN LISTS known)
            string(REGEX MATCH "^[a-z]+" backend "${id}")
            if(backend IN_LIST arg_BACKENDS)
                list(APPEND arg_KERNELS "${id}")
            endif()
        endforeach()
    endif()
    if(NOT arg_KERNELS)
        message(FATAL_ERROR "lbl_add_kernels(${name}): no kernels for backends ${arg_BACKENDS}")
    endif()
    set(dispatch ${LBL_KERNEL_DISPATCH})
    if(arg_DISPATCH)
        set(dispatch ON)
    elseif(arg_NO_DISPATCH)
        set(dispatch OFF)
    endif()
    string(MAKE_C_IDENTIFIER "${name}" function)
    set(dir "${CMAKE_CURRENT_BINARY_DIR}/${name}")
    set(sources "")
    set(entries "")
    set(gl_kernels "")
    set(gl_body "")
    set(backends "")
    set(lattices "")
    set(gl_lattices "")
    set(groups "")
    # The instruction sets of a dispatching build: LBL_KERNEL_ISAS where the project resolved
    # LBL_ISAS (lbl_kernel_isas), else every set. The sweeps stream several fields per direction
    # and are bound by memory: AVX-512 ran them no faster than AVX2 (Zen 5, docs/solvers.md), so
    # where both are built an AVX-512 CPU sweeps with AVX2's sweeper, and the build compiles a third
    # fewer; the widest set built has the sweepers otherwise. The baseline's files are told which
    # (LBL_CPU_DISPATCH_SWEEPER, core/isa.hpp).
    if(DEFINED LBL_KERNEL_ISAS)
        set(isas ${LBL_KERNEL_ISAS})
    else()
        set(isas ${LBL_ALL_ISAS})
    endif()
    if("avx2" IN_LIST isas)
        set(sweeper_isa avx2)
    else()
        list(GET isas 0 sweeper_isa)
    endif()
    foreach(isa IN LISTS isas)
        set(isa_sources_${isa} "")
    endforeach()
    foreach(id IN LISTS arg_KERNELS)
        if(NOT id IN_LIST known)
            message(FATAL_ERROR "lbl_add_kernels(${name}): no kernel '${id}'; kernel_list.inc lists: ${known}")
        endif()
        string(REPLACE "-" ";" t "${id}")
        list(GET t 0 backend)
        list(GET t 1 lattice)
        list(GET t 2 collision)
        list(GET t 3 rest)
        list(GET t 4 density)
        list(APPEND backends "${backend}")
        list(APPEND lattices "${lattice}")
        # A collision on a lattice, with its kernels of every backend, goes in one file: they share
        # the collision's own code (phase matrix, update matrix).
        # The instantiations are the macros of scene/compiled_kernel.hpp and backend/cpu/isa_stepper.hpp,
        # given the kernel's tokens: the C++ declarations are written there alone.
        set(tokens "${backend}, ${lattice}, ${collision}, ${rest}, ${density}")
        string(MAKE_C_IDENTIFIER "${id}" k)
        set(kernel_${k}_declaration "LBL_MAKE_KERNEL(extern, ${tokens})\n")
        string(APPEND entries "    LBL_KERNEL_ENTRY(${tokens}),\n")
        if(backend STREQUAL "gl")
            # The GL kernels in a file of their own, with the table: the CPU files stay shorter.
            list(APPEND gl_lattices "${lattice}")
            list(APPEND gl_kernels "${id}")
            string(APPEND gl_body "LBL_MAKE_KERNEL(, ${tokens})\n")
            continue()
        endif()
        set(group "${lattice}-${collision}-${rest}")
        string(MAKE_C_IDENTIFIER "${group}" g)
        if(NOT group IN_LIST groups)
            list(APPEND groups "${group}")
            set(group_${g}_lattice ${lattice})
            set(group_${g}_kernels "")
            set(group_${g}_steppers "")
            set(group_${g}_sweepers "")
        endif()
        list(APPEND group_${g}_kernels "${id}")
        string(APPEND group_${g}_body "LBL_MAKE_KERNEL(, ${tokens})\n")
        if(backend STREQUAL "cpu")
            # The stepper of each instruction set, in a file of its own (isa_stepper.hpp).
            # The physical model's kernels store float or half (scene::Storage), the others float.
            set(storages float)
            if(collision MATCHES "^physical_")
                list(APPEND storages lbl::half)
            endif()
            foreach(storage IN LISTS storages)
                string(APPEND group_${g}_steppers "LBL_CPU_STEPPER(@isa@, ${storage}, ${tokens})\n")
            endforeach()
            # And the lattice the sweep solver iterates (backend/cpu/sweep.hpp), for sweeper_isa only.
            string(APPEND group_${g}_sweepers "LBL_CPU_SWEEPER(@isa@, ${tokens})\n")
        endif()
    endforeach()
    # The CPU groups spread over a few files of each kind, the longest first into the least loaded
    # (the dense product of an anisotropic phase and the larger lattice cost most): each file parses
    # the headers once and compiles once what its kernels share (the steps' and sweeps' own code),
    # which a file per group paid again for each, and there are still files enough for every core.
    # The GL kernels, the table and what every kernel shares (the sun's split, the GL runtime) go
    # in one file more where there are GL kernels, else in the first CPU file.
    list(SORT groups ORDER DESCENDING)
    set(anisotropic "${groups}")
    list(FILTER anisotropic INCLUDE REGEX "henyey_greenstein")
    list(FILTER groups EXCLUDE REGEX "henyey_greenstein")
    list(PREPEND groups ${anisotropic})
    set(files ${arg_FILES})
    if(NOT files)
        set(files ${LBL_KERNEL_FILES})
    endif()
    if(NOT files)
        # This machine's cores shared among the kinds of file (the baseline's, one per wider
        # instruction set, and the GL kernels'), one of each at least: fewer, larger files cost less
        # in all while every core has one.
        set(kinds 1)
        if(dispatch)
            list(LENGTH isas kinds)
        endif()
        if(gl_kernels)
            math(EXPR kinds "${kinds} + 1")
        endif()
        cmake_host_system_information(RESULT cores QUERY NUMBER_OF_LOGICAL_CORES)
        math(EXPR files "${cores} / ${kinds}")
        if(files LESS 1)
            set(files 1)
        endif()
    endif()
    list(LENGTH groups group_count)
    if(files GREATER group_count)
        set(files ${group_count})
    endif()
    math(EXPR last_file "${files} - 1")
    foreach(b RANGE ${last_file})
        set(file_${b}_load 0)
        foreach(part lattices body kernels)
            set(file_${b}_${part} "")
        endforeach()
        foreach(isa IN LISTS isas)
            set(file_${b}_${isa} "")
        endforeach()
    endforeach()
    foreach(group IN LISTS groups)
        string(MAKE_C_IDENTIFIER "${group}" g)
        set(weight 4)
        if(group MATCHES "henyey_greenstein")
            math(EXPR weight "${weight} + 2")
        endif()
        if(group MATCHES "^d3q27")
            math(EXPR weight "${weight} + 1")
        endif()
        set(b 0)
        foreach(other RANGE ${last_file})
            if(file_${other}_load LESS file_${b}_load)
                set(b ${other})
            endif()
        endforeach()
        math(EXPR file_${b}_load "${file_${b}_load} + ${weight}")
        list(APPEND file_${b}_kernels ${group_${g}_kernels})
        list(APPEND file_${b}_lattices ${group_${g}_lattice})
        string(APPEND file_${b}_body "${group_${g}_body}")
        # Dispatching, the SSE2 steppers are the kernel file's own (it is built for baseline x86-64,
        # scene_backend.hpp); the wider sets get files of their own.
        if(dispatch AND group_${g}_steppers)
            foreach(isa IN LISTS isas)
                if(isa STREQUAL "sse2")
                    continue()
                endif()
                set(steppers "${group_${g}_steppers}")
                if(isa STREQUAL sweeper_isa)
                    string(APPEND steppers "${group_${g}_sweepers}")
                endif()
                string(REPLACE "@isa@" "${isa}" steppers "${steppers}")
                string(APPEND file_${b}_${isa} "${steppers}")
            endforeach()
        endif()
    endforeach()
    list(REMOVE_DUPLICATES lattices)
    list(REMOVE_DUPLICATES backends)
    list(REMOVE_DUPLICATES gl_lattices)
    # What the table's file compiles once for all the files, and the others declare.
    set(shared "")
    foreach(lattice IN LISTS lattices)
        string(APPEND shared "LBL_SUN_SPLIT(, ${lattice})\n")
    endforeach()
    foreach(lattice IN LISTS gl_lattices)
        string(APPEND shared "LBL_GL_RUNTIME(, ${lattice})\n")
    endforeach()
    # The table, after the kernels of its file; those of the others declared.
    set(table_file 0)
    set(table_kernels ${file_0_kernels})
    if(gl_kernels)
        set(table_file gl)
        set(table_kernels ${gl_kernels})
    endif()
    set(declarations "")
    foreach(id IN LISTS arg_KERNELS)
        if(NOT id IN_LIST table_kernels)
            string(MAKE_C_IDENTIFIER "${id}" k)
            string(APPEND declarations "${kernel_${k}_declaration}")
        endif()
    endforeach()
    set(table "
${declarations}
lbl::scene::KernelTable lbl::kernels::${function}() {
    static const std::array entries{
${entries}    };
    return lbl::scene::KernelTable(&lbl::analysis::von_neumann_matrix<Eigen::MatrixXd>,
                                   {std::span<const lbl::scene::KernelEntry>(entries)}, lbl::cpu::kernel_isas);
}
")
    set(table_includes "#include <array>\n\n#include <lbl/kernels/${name}.hpp>\n")
    if(groups)
        foreach(b RANGE ${last_file})
            list(JOIN file_${b}_kernels ", " kernel_names)
            list(REMOVE_DUPLICATES file_${b}_lattices)
            set(includes "#include <lbl/backend/cpu/scene_backend.hpp>\n")
            set(preamble "")
            set(file_table "")
            if(table_file STREQUAL b)
                string(PREPEND includes "${table_includes}")
                set(preamble "${shared}")
                set(file_table "${table}")
            else()
                foreach(lattice IN LISTS file_${b}_lattices)
                    string(APPEND preamble "LBL_SUN_SPLIT(extern, ${lattice})\n")
                endforeach()
            endif()
            set(source "${dir}/kernels-${b}.cpp")
            file(CONFIGURE OUTPUT "${source}" CONTENT
"// Generated by lbl_add_kernels: the scene kernels ${kernel_names}.
${includes}#include <lbl/scene/compiled_kernel.hpp>

${preamble}${file_${b}_body}${file_table}" @ONLY)
            list(APPEND sources "${source}")
            foreach(isa IN LISTS isas)
                if(NOT file_${b}_${isa})
                    continue()
                endif()
                set(isa_source "${dir}/${isa}/kernels-${b}.cpp")
                file(CONFIGURE OUTPUT "${isa_source}" CONTENT
"// Generated by lbl_add_kernels: the CPU steppers of ${kernel_names} for ${isa}.
#include <lbl/backend/cpu/isa_stepper.hpp>
#include <lbl/scene/compiled_kernel.hpp>

${file_${b}_${isa}}" @ONLY)
                list(APPEND isa_sources_${isa} "${isa_source}")
            endforeach()
        endforeach()
    endif()
    if(gl_kernels)
        list(JOIN gl_kernels ", " kernel_names)
        set(source "${dir}/kernels-gl.cpp")
        file(CONFIGURE OUTPUT "${source}" CONTENT
"// Generated by lbl_add_kernels: the scene kernels ${kernel_names}, and the table of ${name}'s kernels.
${table_includes}#include <lbl/backend/gl/scene_backend.hpp>
#include <lbl/scene/compiled_kernel.hpp>

${shared}${gl_body}${table}" @ONLY)
        list(APPEND sources "${source}")
        # Code run once a run on the CPU (the shaders' generation, the table): -O1 (after the
        # configuration's -O3, so it wins), as lbl_add_tool's ONE_SHOT sources.
        if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
            set_source_files_properties("${source}" PROPERTIES COMPILE_OPTIONS "$<$<CONFIG:Release,RelWithDebInfo>:-O1>")
        endif()
    endif()
    file(CONFIGURE OUTPUT "${dir}/include/lbl/kernels/${name}.hpp" CONTENT
"#pragma once
// Generated by lbl_add_kernels: the scene kernels of ${name}.
#include <lbl/scene/kernel.hpp>

namespace lbl::kernels {
lbl::scene::KernelTable ${function}();
}
" @ONLY)
    # The library first, then the instruction sets' (the order build.ninja lists their files in).
    add_library(${name} STATIC ${sources})
    set(isa_libraries "")
    if(dispatch)
        if(NOT CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
            message(FATAL_ERROR "lbl_add_kernels(${name}): DISPATCH is for x86-64 (this is ${CMAKE_SYSTEM_PROCESSOR})")
        endif()
        foreach(isa IN LISTS isas)
            if(isa_sources_${isa})
                set(precompile "")
                if(files GREATER 3)
                    set(precompile PRECOMPILE "<lbl/backend/cpu/isa_stepper.hpp>" "<lbl/scene/compiled_kernel.hpp>")
                endif()
                lbl_isa_library(${name}_${isa} ISA ${isa} KEEP "^_ZN3lbl3cpu17new_scene_s(tepper|weeper)"
                    SOURCES ${isa_sources_${isa}} LINK ${arg_LINK} ${precompile})
                list(APPEND isa_libraries ${name}_${isa})
            endif()
        endforeach()
    endif()
    target_link_libraries(${name} PUBLIC ${isa_libraries})
    # A project that makes the eigensolvers' library itself, later (so that Ninja starts its
    # file after longer ones), sets LBL_EIGENVALUES_LATER.
    if(NOT LBL_EIGENVALUES_LATER)
        lbl_eigenvalues_library()
    endif()
    if(isa_libraries)
        set(built_avx2 0)
        set(built_avx512 0)
        foreach(isa IN LISTS isas)
            set(built_${isa} 1)
        endforeach()
        # The sets built, and the sweepers' (core/isa.hpp): what the baseline's files dispatch to.
        target_compile_definitions(${name} PRIVATE LBL_CPU_DISPATCH=1 LBL_CPU_DISPATCH_AVX2=${built_avx2}
            LBL_CPU_DISPATCH_AVX512=${built_avx512} LBL_CPU_DISPATCH_SWEEPER=${sweeper_isa})
    endif()
    target_link_libraries(${name} PUBLIC lbl_eigenvalues)
    # The kernels share their headers: parsed once, where there are files enough that a
    # precompiled header (as long to make as two files' parse) pays.
    if(files GREATER 3)
        set(headers "<lbl/scene/compiled_kernel.hpp>")
        foreach(backend IN LISTS backends)
            list(APPEND headers "<lbl/backend/${backend}/scene_backend.hpp>")
        endforeach()
        target_precompile_headers(${name} PRIVATE ${headers})
    endif()
    target_include_directories(${name} PUBLIC "$<BUILD_INTERFACE:${dir}/include>")
    target_link_libraries(${name} PUBLIC lbl::lbl)
    if("gl" IN_LIST backends)
        if(NOT TARGET lbl::gl)
            message(FATAL_ERROR "lbl_add_kernels(${name}): GL kernels need the lbl::gl target (OSMesa)")
        endif()
        target_link_libraries(${name} PUBLIC lbl::gl)
    endif()
    if(arg_LINK)
        target_link_libraries(${name} PRIVATE ${arg_LINK})
    endif()
endfunction()
