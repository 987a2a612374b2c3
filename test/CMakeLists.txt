add_subdirectory(plant)
