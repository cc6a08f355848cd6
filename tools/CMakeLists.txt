# tools: the rcac-* executables, one folder per program family (launch/, train/, rollout/, inspect/, bench/), the
# shared CLI helpers (cli/), the Python analysis modules (analysis/) behind the rcac-sweep / rcac-plot /
# rcac-compare entry points, and the user scripts (setup.sh, test.sh, quickstart.sh, rcac-mpirun, slurm-local.sh). Every executable lands in this folder's build directory
# (build/<preset>/tools/rcac-*): rcac-launch starts rcac-learner and rcac-actor from beside itself, and rcac-sweep
# looks for rcac-train there.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
add_subdirectory(rollout)
add_subdirectory(train)
add_subdirectory(launch)
add_subdirectory(inspect)
add_subdirectory(bench)
add_subdirectory(cpu)

# cpu-needs.txt beside the binaries: the instructions this build's -march lets the compiler use anywhere, as
# /proc/cpuinfo names them (the AVX-512, bf16 and AMX kernels, compiled apart and chosen by cpuid at run time, are not
# among them). rcac-sweep's Slurm tasks check their node against it before they start a cell (analysis/cpu_check.py).
set(_rcac_march "")
if(RCAC_NATIVE)
  set(_rcac_march "-march=${RCAC_MARCH}")
endif()
execute_process(COMMAND ${CMAKE_CXX_COMPILER} ${_rcac_march} -dM -E -x c++ /dev/null
                OUTPUT_VARIABLE _rcac_defs ERROR_QUIET)
set(_rcac_isa SSE3=pni SSSE3=ssse3 SSE4_1=sse4_1 SSE4_2=sse4_2 POPCNT=popcnt AES=aes PCLMUL=pclmulqdq AVX=avx
    AVX2=avx2 FMA=fma F16C=f16c BMI=bmi1 BMI2=bmi2 LZCNT=abm MOVBE=movbe ADX=adx SHA=sha_ni VAES=vaes
    VPCLMULQDQ=vpclmulqdq GFNI=gfni AVXVNNI=avx_vnni AVX512F=avx512f AVX512BW=avx512bw AVX512CD=avx512cd
    AVX512DQ=avx512dq AVX512VL=avx512vl AVX512VNNI=avx512_vnni AVX512BF16=avx512_bf16 AVX512VBMI=avx512vbmi
    AVX512VBMI2=avx512_vbmi2 AVX512IFMA=avx512ifma AVX512BITALG=avx512_bitalg AVX512VPOPCNTDQ=avx512_vpopcntdq
    AVX512FP16=avx512_fp16 AMX_TILE=amx_tile AMX_BF16=amx_bf16 AMX_INT8=amx_int8)
set(_rcac_needs "")
foreach(pair ${_rcac_isa})
  string(REPLACE "=" ";" kv ${pair})
  list(GET kv 0 macro)
  list(GET kv 1 flag)
  if(_rcac_defs MATCHES "#define __${macro}__ ")
    list(APPEND _rcac_needs ${flag})
  endif()
endforeach()
list(JOIN _rcac_needs " " _rcac_needs)
cmake_host_system_information(RESULT _rcac_host QUERY HOSTNAME)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/cpu-needs.txt
     "# The CPU instructions the rcac binaries beside this file may use (written by CMake at configure time).\n"
     "build: ${_rcac_march} on ${_rcac_host}, ${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}\n"
     "needs: ${_rcac_needs}\n")

# cmake --install build/release --prefix P: the rcac-* programs in P/bin (rcac-launch starts rcac-learner and
# rcac-actor from beside itself), their data (configs, the task models) and the Python tools in P/share/rcac (the
# binaries find it beside themselves: common/project_paths.cpp), and P/bin/rcac-sweep, rcac-plot and rcac-compare
# as links to the entry points there, which find their modules beside their real path.
include(GNUInstallDirs)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/cpu-needs.txt DESTINATION ${CMAKE_INSTALL_DATADIR}/rcac)
install(TARGETS rcac-launch rcac-learner rcac-actor rcac-train rcac-inspect rcac-bench rcac-rollout rcac-cpu-check
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(PROGRAMS rcac-mpirun DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/configs DESTINATION ${CMAKE_INSTALL_DATADIR}/rcac)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/actor/models DESTINATION ${CMAKE_INSTALL_DATADIR}/rcac/actor)
install(DIRECTORY analysis DESTINATION ${CMAKE_INSTALL_DATADIR}/rcac/tools FILES_MATCHING PATTERN "*.py"
        PATTERN "__pycache__" EXCLUDE)
install(PROGRAMS rcac-sweep rcac-plot rcac-compare DESTINATION ${CMAKE_INSTALL_DATADIR}/rcac/tools)
foreach(tool rcac-sweep rcac-plot rcac-compare)
  install(CODE "file(MAKE_DIRECTORY \"\$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR}\")
    file(CREATE_LINK \"../${CMAKE_INSTALL_DATADIR}/rcac/tools/${tool}\"
         \"\$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR}/${tool}\" SYMBOLIC)")
endforeach()
