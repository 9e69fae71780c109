# Build the generated library (and example) with any C99 compiler: `make`.
CC ?= cc
CFLAGS ?= -std=c99 -Wall -Wextra -Werror -pedantic -O2

all: libsdq_ar10.a

sdq_ar10.o: sdq_ar10.c sdq_ar10.h sdq_ar10_casadi.h
	$(CC) $(CFLAGS) -c sdq_ar10.c -o sdq_ar10.o

libsdq_ar10.a: sdq_ar10.o
	$(AR) rcs libsdq_ar10.a sdq_ar10.o

clean:
	rm -f sdq_ar10.o libsdq_ar10.a sdq_ar10_example

.PHONY: all clean
