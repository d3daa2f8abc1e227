/* The one header bindgen reads for Embree: everything luz uses comes from rtcore.h. */
#include <embree3/rtcore.h>
