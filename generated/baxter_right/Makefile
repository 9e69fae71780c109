# Build the generated library (and example) with any C99 compiler: `make`.
CC ?= cc
CFLAGS ?= -std=c99 -Wall -Wextra -Werror -pedantic -O2

all: libsdq_baxter_right.a sdq_baxter_right_example

sdq_baxter_right.o: sdq_baxter_right.c sdq_baxter_right.h sdq_baxter_right_casadi.h
	$(CC) $(CFLAGS) -c sdq_baxter_right.c -o sdq_baxter_right.o

sdq_baxter_right_cycle.o: sdq_baxter_right_cycle.c sdq_baxter_right.h sdq_baxter_right_casadi.h sdq_baxter_right_cycle.h
	$(CC) $(CFLAGS) -c sdq_baxter_right_cycle.c -o sdq_baxter_right_cycle.o

libsdq_baxter_right.a: sdq_baxter_right.o sdq_baxter_right_cycle.o
	$(AR) rcs libsdq_baxter_right.a sdq_baxter_right.o sdq_baxter_right_cycle.o

sdq_baxter_right_example: example.c libsdq_baxter_right.a
	$(CC) $(CFLAGS) example.c -L. -lsdq_baxter_right -lm -o sdq_baxter_right_example

clean:
	rm -f sdq_baxter_right.o sdq_baxter_right_cycle.o libsdq_baxter_right.a sdq_baxter_right_example

.PHONY: all clean
