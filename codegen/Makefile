# Builds and runs the embedding example against a folder written by
#     casadi-interp codegen PROBLEM.toml --out DIR
#
#     make GEN=path/to/DIR [N=steps] [BUILD=folder]
#
# GEN and BUILD are relative to this folder (codegen/) unless absolute.
GEN ?= ../gen
BUILD ?= build
N ?= 10
CC ?= cc
CFLAGS ?= -std=c99 -Wall -Wextra -Werror -O2

EXAMPLE := $(BUILD)/example

run: $(EXAMPLE)
	$(EXAMPLE) $(N)

$(EXAMPLE): example/main.c $(GEN)/casadi_interp_traj.c $(GEN)/casadi_interp_traj.h
	@mkdir -p $(BUILD)
	$(CC) $(CFLAGS) -I$(GEN) example/main.c $(GEN)/casadi_interp_traj.c -o $@ -lm

clean:
	rm -rf $(BUILD)

.PHONY: run clean
