# The layers of include/lbl/, lowest first: a header may include its own folder's headers and
# those of the folders below it, never one above (tests: layers.include_direction, run by
# lblCheckLayers.cmake). A new folder takes its place here. backend/cpu and backend/gl are layers
# of their own; kernels is the folder of the headers lbl_add_kernels generates in the build tree.
# The umbrella header lbl/lattice.hpp stands above them all.
set(LBL_LAYERS
    core
    io
    descriptor
    layout
    streaming
    populations
    phase
    collision
    codegen
    analysis
    scene
    backend/cpu
    backend/gl
    problems
    render
    reference
    mpi
    kernels)
set(LBL_LAYER_UMBRELLA lattice.hpp)

# Includes that point up and are known, each "<file> -> <included file>" under lbl/: none. An
# entry whose include is gone fails the check too, so one added is removed with its include.
set(LBL_LAYER_EXCEPTIONS)
