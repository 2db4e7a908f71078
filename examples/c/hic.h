/* hic.h -- the generated controller this example is built for, by name: HIC(step_hic) is
 * lwr4plus_step_hic for ROBOT=lwr4plus. robot.h is written by the Makefile (it includes
 * <robot>_ftcal.h, which includes <robot>.h, and <robot>_law.h, and defines ROBOT and NJ). */
#ifndef HIC_H
#define HIC_H

#include "robot.h"

#define HIC_CAT_(a, b) a##_##b
#define HIC_CAT(a, b) HIC_CAT_(a, b)
#define HIC(name) HIC_CAT(ROBOT, name)
#define HIC_STR_(x) #x
#define HIC_STR(x) HIC_STR_(x)

#endif
