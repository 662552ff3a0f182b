"""Digital control laws the host runs through the Lab Master (thesis §8.2b), and their seat."""
