# Build the generated library (and example) with any C99 compiler: `make`.
CC ?= cc
CFLAGS ?= -std=c99 -Wall -Wextra -Werror -pedantic -O2

all: libsdq_baxter_left.a sdq_baxter_left_example

sdq_baxter_left.o: sdq_baxter_left.c sdq_baxter_left.h sdq_baxter_left_casadi.h
	$(CC) $(CFLAGS) -c sdq_baxter_left.c -o sdq_baxter_left.o

sdq_baxter_left_cycle.o: sdq_baxter_left_cycle.c sdq_baxter_left.h sdq_baxter_left_casadi.h sdq_baxter_left_cycle.h
	$(CC) $(CFLAGS) -c sdq_baxter_left_cycle.c -o sdq_baxter_left_cycle.o

libsdq_baxter_left.a: sdq_baxter_left.o sdq_baxter_left_cycle.o
	$(AR) rcs libsdq_baxter_left.a sdq_baxter_left.o sdq_baxter_left_cycle.o

sdq_baxter_left_example: example.c libsdq_baxter_left.a
	$(CC) $(CFLAGS) example.c -L. -lsdq_baxter_left -lm -o sdq_baxter_left_example

clean:
	rm -f sdq_baxter_left.o sdq_baxter_left_cycle.o libsdq_baxter_left.a sdq_baxter_left_example

.PHONY: all clean
