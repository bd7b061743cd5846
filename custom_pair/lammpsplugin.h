/* -*- c++ -*- ----------------------------------------------------------
   shakerdeck: declarations of the LAMMPS plugin ABI (PLUGIN package).

   The lammps wheel does not install lammpsplugin.h; this header declares
   the same small, documented interface: a struct of strings, a creator
   union and a handle, passed to the registration callback that LAMMPS
   hands to the exported lammpsplugin_init().
------------------------------------------------------------------------- */

#ifndef SHAKERDECK_LAMMPSPLUGIN_H
#define SHAKERDECK_LAMMPSPLUGIN_H

extern "C" {

typedef void *(lammpsplugin_factory1) (void *);
typedef void *(lammpsplugin_factory2) (void *, int, char **);

typedef struct {
  const char *version;
  const char *style;
  const char *name;
  const char *info;
  const char *author;
  union {
    lammpsplugin_factory1 *v1;
    lammpsplugin_factory2 *v2;
  } creator;
  void *handle;
} lammpsplugin_t;

typedef void (*lammpsplugin_regfunc)(lammpsplugin_t *, void *);

void lammpsplugin_init(void *, void *, void *);
}

#endif
