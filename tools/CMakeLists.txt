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

# cmake --install build/release --prefix P: the rcac-* programs in P/bin (rcac-launch starts rcac-learner and
# rcac-actor from beside itself), their data (configs, the task models) and the Python tools in P/share/rcac (the
# binaries find it beside themselves: common/project_paths.cpp), and P/bin/rcac-sweep, rcac-plot and rcac-compare
# as links to the entry points there, which find their modules beside their real path.
include(GNUInstallDirs)
install(TARGETS rcac-launch rcac-learner rcac-actor rcac-train rcac-inspect rcac-bench rcac-rollout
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
