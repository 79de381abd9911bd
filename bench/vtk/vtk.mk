# bench/vtk/vtk.mk -- `make bench-vtk`: wavecast against VTK's CPU ray caster
# (vtkFixedPointVolumeRayCastMapper), same frames, images checked to agree.
# Installs VTK from PyPI into $(B)/vtk-venv on first use; not part of make check.
#   make bench-vtk                      full run, rewrites bench/vtk.md and docs/vtk_*.png
#   make bench-vtk VTK_BENCH_ARGS=--quick   a few frames, for trying it out
# Included by the top Makefile (-include bench/vtk/vtk.mk).

.PHONY: bench-vtk
VTK_BENCH_ARGS ?=
VTK_DRIVER := $(B)/bench/vtk/wavecast_frames

$(VTK_DRIVER): bench/vtk/wavecast_frames.c include/wavecast.h demo/builtin.h $(BUILTIN_OBJ) $(STATIC)
	@mkdir -p $(@D)
	@$(if $(Q),echo "  CC      $<")
	$(Q)$(CC) $(ALL_CPPFLAGS) -Idemo $(ALL_CFLAGS) $< $(BUILTIN_OBJ) $(STATIC) $(LDFLAGS) $(LIBS) -o $@

bench-vtk: $(VTK_DRIVER)
	$(Q)B=$(B) sh bench/vtk/run.sh --driver $(VTK_DRIVER) $(VTK_BENCH_ARGS)
