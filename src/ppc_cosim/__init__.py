"""ppc-cosim: the prescribed-performance super-twisting controller of Vo, Truong
and Kang (Sensors 2022), its SMC/TSMC/FTSMC baselines and the uncertain 3-DoF
manipulator, as FMI 2.0 co-simulation FMUs orchestrated with FMPy."""

__version__ = "0.1.0"
