# Build the generated library (and example) with any C99 compiler: `make`.
CC ?= cc
CFLAGS ?= -std=c99 -Wall -Wextra -Werror -pedantic -O2

all: libsdq_baxter_dual.a

sdq_baxter_dual.o: sdq_baxter_dual.c sdq_baxter_dual.h sdq_baxter_dual_casadi.h
	$(CC) $(CFLAGS) -c sdq_baxter_dual.c -o sdq_baxter_dual.o

sdq_baxter_dual_cycle.o: sdq_baxter_dual_cycle.c sdq_baxter_dual.h sdq_baxter_dual_casadi.h sdq_baxter_dual_cycle.h sdq_baxter_dual_qp.h
	$(CC) $(CFLAGS) -c sdq_baxter_dual_cycle.c -o sdq_baxter_dual_cycle.o

sdq_baxter_dual_qp.o: sdq_baxter_dual_qp.c sdq_baxter_dual.h sdq_baxter_dual_casadi.h sdq_baxter_dual_cycle.h sdq_baxter_dual_qp.h
	$(CC) $(CFLAGS) -c sdq_baxter_dual_qp.c -o sdq_baxter_dual_qp.o

libsdq_baxter_dual.a: sdq_baxter_dual.o sdq_baxter_dual_cycle.o sdq_baxter_dual_qp.o
	$(AR) rcs libsdq_baxter_dual.a sdq_baxter_dual.o sdq_baxter_dual_cycle.o sdq_baxter_dual_qp.o

clean:
	rm -f sdq_baxter_dual.o sdq_baxter_dual_cycle.o sdq_baxter_dual_qp.o libsdq_baxter_dual.a sdq_baxter_dual_example

.PHONY: all clean
