#!/usr/bin/env bash
# Build fmusim, the Modelica Association's reference FMI host (C, 2-Clause BSD; its sources beside this
# script, tests/hosts/reference-fmus/README.md) against Debian's libxml2, minizip and SUNDIALS 6
# (apt-get install libxml2-dev libminizip-dev libsundials-dev):
#   tests/hosts/build_fmusim.sh OUTPUT_BINARY
set -euo pipefail
out=$(realpath -m "${1:?usage: build_fmusim.sh OUTPUT_BINARY}")
cd "$(dirname "$0")/reference-fmus/fmusim"
# SUNDIALS 6 (Debian 12) has no SUN_COMM_NULL (a SUNDIALS 7 name); fmusim only passes it to SUNContext_Create
${CC:-gcc} -O2 -w -std=gnu11 '-DFMUSIM_VERSION="c8d4e6d"' -DSUN_COMM_NULL=NULL -I. -I../include \
    -I/usr/include/libxml2 -I/usr/include/minizip -I/usr/include/sundials \
    ../src/FMI.c ../src/FMI1.c ../src/FMI2.c ../src/FMI3.c ../src/structured_variable_name.yy.c \
    ../src/structured_variable_name.tab.c csv.c FMIUtil.c FMIEuler.c FMICVode.c FMIModelDescription.c \
    FMIBuildDescription.c FMIRecorder.c FMIZip.c FMISimulation.c FMIStaticInput.c FMI1CSSimulation.c \
    FMI1MESimulation.c FMI2CSSimulation.c FMI2MESimulation.c FMI3CSSimulation.c FMI3MESimulation.c \
    fmusim.c miniunzip.c -o "$out" \
    -lxml2 -lminizip -lz -lsundials_cvode -lsundials_nvecserial -lsundials_sunmatrixdense \
    -lsundials_sunlinsoldense -lm -ldl
