/* low: a base file that reaches up into the scene layer (the planted fault). */
#include "high.h"
