# Build the generated library (and example) with any C99 compiler: `make`.
CC ?= cc
CFLAGS ?= -std=c99 -Wall -Wextra -Werror -pedantic -O2

all: libsdq_test_chain.a sdq_test_chain_example

sdq_test_chain.o: sdq_test_chain.c sdq_test_chain.h sdq_test_chain_casadi.h
	$(CC) $(CFLAGS) -c sdq_test_chain.c -o sdq_test_chain.o

sdq_test_chain_cycle.o: sdq_test_chain_cycle.c sdq_test_chain.h sdq_test_chain_casadi.h sdq_test_chain_cycle.h
	$(CC) $(CFLAGS) -c sdq_test_chain_cycle.c -o sdq_test_chain_cycle.o

libsdq_test_chain.a: sdq_test_chain.o sdq_test_chain_cycle.o
	$(AR) rcs libsdq_test_chain.a sdq_test_chain.o sdq_test_chain_cycle.o

sdq_test_chain_example: example.c libsdq_test_chain.a
	$(CC) $(CFLAGS) example.c -L. -lsdq_test_chain -lm -o sdq_test_chain_example

clean:
	rm -f sdq_test_chain.o sdq_test_chain_cycle.o libsdq_test_chain.a sdq_test_chain_example

.PHONY: all clean
