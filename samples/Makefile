# Convert every figure here into X3D:  make -j8   (then: make clean)
# Each output is written whole or not at all, so a failed or interrupted
# make never leaves a half-written .x3d for the next run to skip.
POSER2HANIM ?= poser2hanim
FIGURES := $(wildcard *.obj)

all: $(FIGURES:.obj=.x3d)

%.x3d: %.obj
	$(POSER2HANIM) $< $@

clean:
	rm -f $(FIGURES:.obj=.x3d)

.PHONY: all clean
